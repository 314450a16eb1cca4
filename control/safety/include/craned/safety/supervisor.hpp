// The braking supervisor: which controller drives the trolley, decided once
// per cycle from the commands, the fault input, the crane's rest state and the
// nearest obstacle against the danger zone. Pure logic: the caller steps it
// with the time and every input; it allocates nothing and keeps no clock.
//
// Modes and transitions (every one is unit-tested, tests/safety):
//   IDLE    --goto------------------------------------------------> MOVING
//   MOVING  --obstacle distance d <= zone length L-----------------> BRAKING (obstacle)
//           (also raises "unavoidable" with the predicted impact speed
//            when d < the front reach: the payload would get there anyway)
//   MOVING  --travelling towards a side no scanner covers-----------> BRAKING (uncovered)
//           (raises "coverage lost")
//   MOVING  --stop-------------------------------------------------> BRAKING (stop)
//   MOVING  --the nominal controller arrived------------------------> IDLE
//   MOVING  --goto: new target, stays MOVING (refused when its direction is
//             not covered)
//   IDLE    --goto towards a side no scanner covers: refused with the reason
//   BRAKING --at rest, braking for an obstacle or lost coverage------> HOLDING
//   BRAKING --at rest, braking on a stop command---------------------> IDLE
//   BRAKING --stop: the reason becomes "stop"
//   HOLDING --the way to the target is clear (path_clear: the corridor
//             towards it covered and clear for clear_time_s, and the zone
//             of the new motion fits; SafetyCycle decides) AND
//             (auto_resume or a resume command)---------------------> MOVING
//   HOLDING --goto whose way is clear (goto_allowed: e.g. away from the
//             obstacle)---------------------------------------------> MOVING (new target)
//   HOLDING --goto whose way is not clear: refused with the reason, stays HOLDING
//   HOLDING --resume while the way is not clear: refused with the reason
//   HOLDING --stop-------------------------------------------------> IDLE
//   any     --estop command---------------------------------------> ESTOP  (brakes, latched)
//   any but ESTOP --fault input------------------------------------> FAULT  (brakes, latched)
//   FAULT   --reset, at rest and the fault input cleared------------> IDLE
//   ESTOP   --reset, at rest-------------------------------------> IDLE (FAULT if the fault input
//   is set) (start) --start_latched()------------------------------------> FAULT before the first
//   step:
//             a daemon comes up (and restarts) with no motion until a RESET
// A command that does not apply in the current mode is rejected with an
// event that says why (Refusal, and for RESUME how long the corridor has
// been clear of how long it must be).
// Priority within one cycle: estop > fault > everything else.
//
// Threads: real-time cycle.
#pragma once

#include <array>
#include <cstdint>

namespace craned::safety {

enum class Mode : std::uint8_t { kIdle, kMoving, kBraking, kHolding, kFault, kEstop };
const char* to_string(Mode m);

enum class Command : std::uint8_t { kNone, kGoto, kStop, kResume, kEstop, kReset };
/// "GOTO", "STOP", ... (the IDL's COMMAND_* names; "NONE").
const char* to_string(Command c);

enum class EventType : std::uint8_t {
  kModeChange,       ///< from -> to
  kBrakeDecision,    ///< value: obstacle distance d (m), value2: zone length L (m)
  kUnavoidable,      ///< value: predicted impact speed (m/s), value2: d (m)
  kArrived,          ///< the nominal controller reached its target
  kCommandRejected,  ///< command: which one; refusal: why
  kCoverageLost,     ///< braking: the direction of travel is not covered by any scanner
};
/// "MODE_CHANGE", "BRAKE_DECISION", "UNAVOIDABLE", "ARRIVED",
/// "COMMAND_REJECTED", "COVERAGE_LOST" (the IDL's EVENT_* names where it has one).
const char* to_string(EventType e);

/// Why a command was rejected (EventType::kCommandRejected).
enum class Refusal : std::uint8_t {
  kNotInMode,           ///< the command does not apply in this mode
  kTripped,             ///< an ESTOP or a fault took over in this very cycle
  kLatched,             ///< FAULT / ESTOP: only RESET applies
  kNotAtRest,           ///< RESET while the crane still moves or swings
  kFaultPresent,        ///< RESET of FAULT while the fault input is still set
  kNotClearLongEnough,  ///< RESUME, GOTO while HOLDING: the corridor towards the target;
                        ///< value = clear so far (s), value2 = clear_time_s
  kNotCovered,          ///< GOTO, RESUME: no usable scanner covers the corridor towards the
                        ///< target; value = its direction (+1: +x, -1: -x)
};

/// A refusal with its values (as in Event), for SupervisorInput.
struct RefusalInfo {
  Refusal why = Refusal::kNotInMode;
  double value = 0.0;
  double value2 = 0.0;
};

struct Event {
  EventType type = EventType::kModeChange;
  Refusal refusal = Refusal::kNotInMode;  ///< kCommandRejected only
  double t_s = 0.0;
  Mode from = Mode::kIdle;
  Mode to = Mode::kIdle;
  Command command = Command::kNone;
  double value = 0.0;
  double value2 = 0.0;
};

/// A fixed-size list of the events of one cycle (no allocation).
struct EventList {
  static constexpr int kCapacity = 8;
  std::array<Event, kCapacity> items{};
  int count = 0;
  int dropped = 0;  ///< events that did not fit
  void push(const Event& e) {
    if (count < kCapacity) {
      items[static_cast<std::size_t>(count++)] = e;
    } else {
      ++dropped;
    }
  }
  void clear() { count = dropped = 0; }
  const Event* begin() const { return items.data(); }
  const Event* end() const { return items.data() + count; }
};

/// One-shot commands of this cycle (true = issued now).
struct Commands {
  bool go_to = false;
  double target_m = 0.0;  ///< for go_to
  bool stop = false;
  bool resume = false;
  bool estop = false;
  bool reset = false;
};

struct SupervisorSettings {
  bool auto_resume = false;
  double clear_hysteresis_m = 0.2;  ///< clear = no obstacle or d > L + this (SafetyCycle) ...
  double clear_time_s = 2.0;        ///< ... for this long
};

struct SupervisorInput {
  double t_s = 0.0;
  Commands commands;
  bool fault = false;    ///< the fault input (level)
  bool at_rest = false;  ///< the measured state is at rest
  bool arrived = false;  ///< the nominal controller completed its move
  bool obstacle_present = false;
  double obstacle_distance_m = 0.0;  ///< d
  double zone_length_m = 0.0;        ///< L
  double front_reach_m = 0.0;        ///< unavoidable when d < this
  double impact_speed_mps = 0.0;     ///< reported with "unavoidable"
  // The directions of travel (SafetyCycle watches both corridors and says):
  bool uncovered = false;    ///< MOVING: travelling towards a side no scanner covers
  bool goto_allowed = true;  ///< this cycle's GOTO: IDLE/MOVING its direction is
                             ///< covered; HOLDING its way is clear (as path_clear)
  RefusalInfo goto_refusal;  ///< why not
  bool path_clear = false;   ///< HOLDING: the way to the present target is clear
  RefusalInfo path_refusal;  ///< why not
};

/// Which controller drives the trolley this cycle.
enum class Actuation : std::uint8_t {
  kNone,     ///< zero force (nothing has run yet)
  kNominal,  ///< the nominal controller towards target_m
  kBraking,  ///< the braking controller
  kHold,     ///< IDLE: keep the last controller that ran (holds the crane where it is)
};

/// kUncovered: the direction of travel lost its scanner coverage.
enum class BrakeReason : std::uint8_t { kNone, kObstacle, kStop, kFault, kEstop, kUncovered };

struct SupervisorOutput {
  Mode mode = Mode::kIdle;
  Actuation actuation = Actuation::kNone;
  bool start_nominal = false;  ///< (re)start the nominal controller this cycle
  bool start_braking = false;  ///< the braking decision: start the braking controller now
  bool has_target = false;
  double target_m = 0.0;
  BrakeReason reason = BrakeReason::kNone;
  EventList events;
};

class Supervisor {
 public:
  explicit Supervisor(const SupervisorSettings& s) : s_(s) {}
  /// Allocation-free. `out` is overwritten (its events cleared first).
  void step(const SupervisorInput& in, SupervisorOutput& out);
  SupervisorOutput step(const SupervisorInput& in) {
    SupervisorOutput out;
    step(in, out);
    return out;
  }
  Mode mode() const { return mode_; }
  const SupervisorSettings& settings() const { return s_; }
  /// Before the first step: start latched in FAULT (no event; the caller
  /// reports the mode it starts in). Only a RESET at rest with the fault
  /// input clear leaves it.
  void start_latched() {
    mode_ = Mode::kFault;
    reason_ = BrakeReason::kFault;
    has_target_ = false;
  }

 private:
  void enter(Mode to, const SupervisorInput& in, SupervisorOutput& out);
  void reject(Command c, const SupervisorInput& in, SupervisorOutput& out,
              Refusal why = Refusal::kNotInMode, double value = 0.0, double value2 = 0.0);

  SupervisorSettings s_;
  Mode mode_ = Mode::kIdle;
  BrakeReason reason_ = BrakeReason::kNone;
  bool has_target_ = false;
  double target_m_ = 0.0;
};

}  // namespace craned::safety
