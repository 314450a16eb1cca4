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
//   real-time loop         RtChannels::events     DdsBridge publisher thread
//   DdsBridge cmd reader   RtChannels::commands   real-time loop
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
  kStarted = 1,
  kStopping = 2,
  kModeChange = 3,  ///< mode_from -> mode_to
  kFault = 4,       ///< reason names the fault
  kFaultCleared = 5,
  kBrakeDecision = 6,    ///< value = obstacle distance, m
  kUnavoidable = 7,      ///< value = predicted impact speed, m/s
  kCommandAccepted = 8,  ///< command_* name the command; value = GOTO target, m
  kCommandRejected = 9,  ///< command_* name the command; reason names field and value
  kOverrun = 10,         ///< value = lateness of the cycle, s
};

/// Command kinds (the IDL's COMMAND_* constants, same values).
enum class CommandKind : std::uint8_t {
  kGoto = 0,
  kStop = 1,
  kResume = 2,
  kEstop = 3,
  kReset = 4,
};

/// "IDLE", "MOVING", ... ("?" for a value outside the enum).
const char* to_string(Mode mode) noexcept;
/// "MODE_CHANGE", "COMMAND_ACCEPTED", ...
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
/// sequence number. For kCommandAccepted/kCommandRejected, command_sequence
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
};

/// A validated command for the loop. Everything in it has been checked
/// (kind known; for kGoto target_m finite and inside the travel limits), so
/// the loop only decides whether the command fits the current mode; if it
/// does not, it pushes a kCommandRejected EventRecord saying why.
struct CommandRecord {
  std::uint64_t received_ns = 0;  ///< when the reader took it, ns (CLOCK_MONOTONIC)
  std::uint32_t sequence = 0;     ///< the sender's sequence number
  CommandKind kind = CommandKind::kStop;
  double target_m = 0.0;  ///< kGoto: target position, m
  char sender[kIdMaxLength + 1] = {};
};

static_assert(std::is_trivially_copyable_v<StateRecord>);
static_assert(std::is_trivially_copyable_v<EventRecord>);
static_assert(std::is_trivially_copyable_v<CommandRecord>);

/// Queue sizes. State: a few cycles of slack for the publisher thread.
/// Events: bursts (a brake decision, a mode change, an overrun in one cycle).
using StateQueue = rt::SpscQueue<StateRecord, 64>;
using EventQueue = rt::SpscQueue<EventRecord, 256>;
using CommandQueue = rt::SpscQueue<CommandRecord, 16>;

/// The three queues between the loop and the DDS threads. Owned by the
/// application (it outlives both the loop and the DdsBridge); about 80 KB, so
/// allocate it once at start-up (e.g. std::make_unique<RtChannels>()).
struct RtChannels {
  StateQueue state;       ///< loop -> publisher
  EventQueue events;      ///< loop -> publisher
  CommandQueue commands;  ///< command reader -> loop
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
  set_text(e.reason, reason);
  return e;
}

}  // namespace craned::dds
