// The records that cross between the real-time control loop and the DDS
// threads, and the queues that carry them. Plain, fixed-size, trivially
// copyable structs: the real-time thread fills one on its stack and pushes it
// with SpscQueue::try_push (no allocation, no lock, no DDS call). The DDS
// publisher thread turns them into craned/state and craned/event samples; the
// command reader thread turns accepted craned/command samples into
// CommandRecords for the loop.
//
//   thread                 pushes                 pops
//   real-time loop         RtChannels::state      DdsBridge publisher thread
//   real-time loop         RtChannels::events     EventHub thread (journal, DDS)
//   DdsBridge cmd reader   RtChannels::commands   real-time loop (GOTO RESUME RESET)
//   DdsBridge cmd reader   RtChannels::stops      real-time loop (STOP ESTOP)
//
// Every function in this header is noexcept and allocation-free, so it may be
// called inside the real-time cycle.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>

#include "craned/records/cycle_fields.hpp"
#include "craned/rt/fixed_text.hpp"
#include "craned/rt/spsc_queue.hpp"

namespace craned::dds {

/// Longest crane id and sender name (the IDL's string<31>).
inline constexpr std::size_t kIdMaxLength = 31;
/// Longest event reason (the IDL's string<127>).
inline constexpr std::size_t kReasonMaxLength = 127;

/// The daemon's operating mode (craned::Mode in the IDL, same values).
enum class Mode : std::uint8_t {
  kIdle = 0,     ///< no motion commanded
  kMoving = 1,   ///< positioning towards the target
  kBraking = 2,  ///< anti-swing braking
  kHolding = 3,  ///< stopped in front of an obstacle, waiting for RESUME
  kFault = 4,    ///< latched fault, needs RESET
  kEstop = 5,    ///< emergency stop, needs RESET
};

/// What an event reports (craned::EventKind in the IDL, same values).
enum class EventKind : std::uint8_t {
  kInfo = 0,
  kStarted = 1,           ///< mode_from = mode_to = the mode the daemon starts in
  kStopping = 2,          ///< mode_from = mode_to = the last mode
  kModeChange = 3,        ///< mode_from -> mode_to
  kFault = 4,             ///< a fault input was raised; reason names the cause
  kFaultInputsClear = 5,  ///< every fault input is clear; the FAULT mode stays latched until RESET
  kBrakeDecision = 6,     ///< value = obstacle distance, m; zone_length_m = L
  kUnavoidable = 7,       ///< value = predicted impact speed, m/s
  kCommandApplied = 8,    ///< the loop applied command_*; value = GOTO target, m
  kCommandRejected = 9,   ///< the command reader refused command_* (never reached the loop)
  kOverrun = 10,          ///< value = lateness of the cycle, s
  kCommandRefused = 11,   ///< the loop refused command_* in its mode; reason = the loop's reason
  kCraneIdConflict = 12,  ///< another participant writes craned/state for our crane id
  kStopReport = 13,  ///< a real braking ended at rest; value = observed reach, m (reason: both)
  kStopShort = 14,   ///< the diagnostic: that stop needed more than predicted; value = shortfall, m
  kStopLate = 15,    ///< the diagnostic: that stop took longer than predicted; value = excess, s
  kStopHistoryError = 16,  ///< the stop history cannot be written; reason: file, cause, margins
};
inline constexpr int kEventKinds = 17;

/// Command kinds (the IDL's COMMAND_* constants, same values).
enum class CommandKind : std::uint8_t {
  kGoto = 0,
  kStop = 1,
  kResume = 2,
  kEstop = 3,
  kReset = 4,
  kResetStopMargins = 5,  ///< the stop monitor's widened region margins back to the learned model
  kHome = 6,              ///< run the trolley drive's homing procedure (homing.method: drive)
};

/// "IDLE", "MOVING", ... ("?" for a value outside the enum).
const char* to_string(Mode mode) noexcept;
/// "MODE_CHANGE", "COMMAND_APPLIED", ...
const char* to_string(EventKind kind) noexcept;
/// "GOTO", "STOP", "RESUME", "ESTOP", "RESET".
const char* to_string(CommandKind kind) noexcept;

/// The fixed-size text helpers of craned_rt (allocation-free, RT).
using rt::set_text;
using rt::text_view;

/// One control cycle, pushed by the loop once per cycle: the `dds` fields of
/// the cycle record's table (craned/records/cycle_fields.hpp; units and
/// meanings there), the members of craned::State in the IDL. The crane id is
/// added by the publisher.
struct StateRecord {
  CRANED_CYCLE_FIELDS(CRANED_RECORD_MEMBER_DDS)
};

/// Something that happened. The publisher adds the crane id and the event
/// sequence number. For the command verdicts (kCommandApplied, kCommandRefused,
/// kCommandRejected), command_sequence
/// and command_sender name the command answered (copy them from the
/// CommandRecord), so that the sender can match the answer.
struct EventRecord {
  std::uint64_t stamp_ns = 0;  ///< ns (CLOCK_MONOTONIC)
  EventKind kind = EventKind::kInfo;
  Mode mode_from = Mode::kFault;
  Mode mode_to = Mode::kFault;
  double x_m = 0.0;  ///< state at the event
  double v_mps = 0.0;
  double theta_rad = 0.0;
  double theta_dot_radps = 0.0;
  double value = 0.0;  ///< kind-dependent, see EventKind
  std::uint32_t command_sequence = 0;
  char command_sender[kIdMaxLength + 1] = {};
  char reason[kReasonMaxLength + 1] = {};  ///< set with set_text()
  bool obstacle_present = false;           ///< the obstacle at the event (from the state)
  double obstacle_distance_m = 0.0;
  double zone_length_m = 0.0;  ///< danger zone length at the event, m
};

/// A validated command for the loop. Everything in it has been checked
/// (kind known; for kGoto target_m finite and inside the travel limits), so
/// the loop only decides whether the command fits the current mode, and
/// answers it with exactly one verdict (make_verdict: kCommandApplied or
/// kCommandRefused carrying sequence and sender).
struct CommandRecord {
  std::uint64_t received_ns = 0;  ///< when the reader took it, ns (CLOCK_MONOTONIC)
  std::uint32_t sequence = 0;     ///< the sender's sequence number
  CommandKind kind = CommandKind::kStop;
  double target_m = 0.0;  ///< kGoto: target position, m
  /// The sender: the NAME of the writer's partition craned/ID/NAME, which
  /// DDS Security's permissions tie to the certificate (authenticated true).
  char sender[kIdMaxLength + 1] = {};
  bool authenticated = false;  ///< the participant ran with DDS Security
};

static_assert(std::is_trivially_copyable_v<StateRecord>);
static_assert(std::is_trivially_copyable_v<EventRecord>);
static_assert(std::is_trivially_copyable_v<CommandRecord>);

/// Queue sizes. State: a few cycles of slack for the publisher thread.
/// Events: bursts (a brake decision, a mode change, an overrun, the verdicts
/// of the commands taken in one cycle). Commands: GOTO, RESUME, RESET (a
/// flood fills it and is rejected "queue full"). Stops: STOP and ESTOP only,
/// never shared with the others; the loop empties it every cycle, and when it
/// is full the reader keeps the newest STOP and ESTOP and retries (a stop is
/// never dropped for want of room).
using StateQueue = rt::SpscQueue<StateRecord, 64>;
using EventQueue = rt::SpscQueue<EventRecord, 256>;
using CommandQueue = rt::SpscQueue<CommandRecord, 16>;
using StopQueue = rt::SpscQueue<CommandRecord, 64>;

/// The queues between the loop and the other threads. Owned by the
/// application (it outlives the loop, the EventHub and the DdsBridge); about
/// 90 KB, so allocate it once at start-up (e.g. std::make_unique<RtChannels>()).
struct RtChannels {
  StateQueue state;       ///< loop -> DDS publisher
  EventQueue events;      ///< loop -> EventHub (events and command verdicts)
  CommandQueue commands;  ///< command reader -> loop: GOTO, RESUME, RESET
  StopQueue stops;        ///< command reader -> loop: STOP, ESTOP (take these first)
};

/// Builds an event from the current state (allocation-free).
inline EventRecord make_event(EventKind kind, std::uint64_t stamp_ns, Mode mode_from, Mode mode_to,
                              const StateRecord& at, double value,
                              std::string_view reason) noexcept {
  EventRecord e;
  e.stamp_ns = stamp_ns;
  e.kind = kind;
  e.mode_from = mode_from;
  e.mode_to = mode_to;
  e.x_m = at.x_m;
  e.v_mps = at.v_mps;
  e.theta_rad = at.theta_rad;
  e.theta_dot_radps = at.theta_dot_radps;
  e.value = value;
  e.obstacle_present = at.obstacle_present;
  e.obstacle_distance_m = at.obstacle_distance_m;
  e.zone_length_m = at.zone_length_m;
  set_text(e.reason, reason);
  return e;
}

/// The loop's verdict on one command it took (allocation-free): kind
/// kCommandApplied or kCommandRefused, the command's sequence and sender,
/// mode_from/mode_to around the cycle that decided, and the exact reason
/// ("GOTO target_m = 3.5 m", "RESUME refused: corridor clear for 0.4 s of
/// 2.0 s"). Push it on RtChannels::events.
inline EventRecord make_verdict(const CommandRecord& c, bool applied, std::uint64_t stamp_ns,
                                Mode mode_from, Mode mode_to, const StateRecord& at,
                                std::string_view reason) noexcept {
  EventRecord e =
      make_event(applied ? EventKind::kCommandApplied : EventKind::kCommandRefused, stamp_ns,
                 mode_from, mode_to, at, c.kind == CommandKind::kGoto ? c.target_m : 0.0, reason);
  e.command_sequence = c.sequence;
  set_text(e.command_sender, text_view(c.sender));
  return e;
}

}  // namespace craned::dds
