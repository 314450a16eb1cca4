#include "craned/safety/supervisor.hpp"

namespace craned::safety {

const char* to_string(Mode m) {
  switch (m) {
    case Mode::kIdle:
      return "IDLE";
    case Mode::kMoving:
      return "MOVING";
    case Mode::kBraking:
      return "BRAKING";
    case Mode::kHolding:
      return "HOLDING";
    case Mode::kFault:
      return "FAULT";
    case Mode::kEstop:
      return "ESTOP";
  }
  return "?";
}

const char* to_string(Command c) {
  switch (c) {
    case Command::kNone:
      return "NONE";
    case Command::kGoto:
      return "GOTO";
    case Command::kStop:
      return "STOP";
    case Command::kResume:
      return "RESUME";
    case Command::kEstop:
      return "ESTOP";
    case Command::kReset:
      return "RESET";
  }
  return "?";
}

const char* to_string(EventType e) {
  switch (e) {
    case EventType::kModeChange:
      return "MODE_CHANGE";
    case EventType::kBrakeDecision:
      return "BRAKE_DECISION";
    case EventType::kUnavoidable:
      return "UNAVOIDABLE";
    case EventType::kArrived:
      return "ARRIVED";
    case EventType::kCommandRejected:
      return "COMMAND_REJECTED";
    case EventType::kCoverageLost:
      return "COVERAGE_LOST";
  }
  return "?";
}

namespace {
bool braking_runs_in(Mode m) {
  return m == Mode::kBraking || m == Mode::kHolding || m == Mode::kFault || m == Mode::kEstop;
}
}  // namespace

void Supervisor::enter(Mode to, const SupervisorInput& in, SupervisorOutput& out) {
  if (to == mode_) return;
  Event e;
  e.type = EventType::kModeChange;
  e.t_s = in.t_s;
  e.from = mode_;
  e.to = to;
  out.events.push(e);
  if (to == Mode::kMoving) out.start_nominal = true;
  if (braking_runs_in(to) && !braking_runs_in(mode_)) out.start_braking = true;
  mode_ = to;
}

void Supervisor::reject(Command c, const SupervisorInput& in, SupervisorOutput& out, Refusal why,
                        double value, double value2) {
  Event e;
  e.type = EventType::kCommandRejected;
  e.refusal = why;
  e.t_s = in.t_s;
  e.from = e.to = mode_;
  e.command = c;
  e.value = value;
  e.value2 = value2;
  out.events.push(e);
}

void Supervisor::step(const SupervisorInput& in, SupervisorOutput& out) {
  out.events.clear();
  out.start_nominal = out.start_braking = false;
  const Commands& c = in.commands;
  const Mode before = mode_;

  if (c.estop && mode_ != Mode::kEstop) {
    reason_ = BrakeReason::kEstop;
    enter(Mode::kEstop, in, out);
  } else if (in.fault && mode_ != Mode::kFault && mode_ != Mode::kEstop) {
    reason_ = BrakeReason::kFault;
    enter(Mode::kFault, in, out);
  }
  const bool tripped = mode_ != before;  // e-stop or fault this cycle: other commands wait

  if (tripped) {
    if (c.go_to) reject(Command::kGoto, in, out, Refusal::kTripped);
    if (c.stop && !c.estop) reject(Command::kStop, in, out, Refusal::kTripped);
    if (c.resume) reject(Command::kResume, in, out, Refusal::kTripped);
    if (c.reset) reject(Command::kReset, in, out, Refusal::kTripped);
  } else {
    switch (mode_) {
      case Mode::kIdle:
        if (c.resume) reject(Command::kResume, in, out);
        if (c.reset) reject(Command::kReset, in, out);
        if (c.go_to && !in.goto_allowed) {
          reject(Command::kGoto, in, out, in.goto_refusal.why, in.goto_refusal.value,
                 in.goto_refusal.value2);
        } else if (c.go_to) {
          has_target_ = true;
          target_m_ = c.target_m;
          reason_ = BrakeReason::kNone;
          enter(Mode::kMoving, in, out);
        }
        break;

      case Mode::kMoving:
        if (c.resume) reject(Command::kResume, in, out);
        if (c.reset) reject(Command::kReset, in, out);
        if (in.obstacle_present && in.obstacle_distance_m <= in.zone_length_m) {
          Event d;
          d.type = EventType::kBrakeDecision;
          d.t_s = in.t_s;
          d.from = d.to = mode_;
          d.value = in.obstacle_distance_m;
          d.value2 = in.zone_length_m;
          out.events.push(d);
          if (in.obstacle_distance_m < in.front_reach_m) {
            Event u = d;
            u.type = EventType::kUnavoidable;
            u.value = in.impact_speed_mps;
            u.value2 = in.obstacle_distance_m;
            out.events.push(u);
          }
          reason_ = c.stop ? BrakeReason::kStop : BrakeReason::kObstacle;
          if (c.go_to) reject(Command::kGoto, in, out);
          enter(Mode::kBraking, in, out);
        } else if (in.uncovered || c.stop) {
          if (c.stop) {
            reason_ = BrakeReason::kStop;
          } else {
            Event u;
            u.type = EventType::kCoverageLost;
            u.t_s = in.t_s;
            u.from = u.to = mode_;
            out.events.push(u);
            reason_ = BrakeReason::kUncovered;
          }
          if (c.go_to) reject(Command::kGoto, in, out);
          enter(Mode::kBraking, in, out);
        } else if (c.go_to && !in.goto_allowed) {
          reject(Command::kGoto, in, out, in.goto_refusal.why, in.goto_refusal.value,
                 in.goto_refusal.value2);
        } else if (c.go_to) {
          target_m_ = c.target_m;
          out.start_nominal = true;
        } else if (in.arrived) {
          Event a;
          a.type = EventType::kArrived;
          a.t_s = in.t_s;
          a.from = a.to = mode_;
          a.value = target_m_;
          out.events.push(a);
          enter(Mode::kIdle, in, out);
        }
        break;

      case Mode::kBraking:
        if (c.go_to) reject(Command::kGoto, in, out);
        if (c.resume) reject(Command::kResume, in, out);
        if (c.reset) reject(Command::kReset, in, out);
        if (c.stop) reason_ = BrakeReason::kStop;
        if (in.at_rest)
          enter(reason_ == BrakeReason::kStop ? Mode::kIdle : Mode::kHolding, in, out);
        break;

      case Mode::kHolding: {
        if (c.reset) reject(Command::kReset, in, out);
        if (c.stop) {
          if (c.resume) reject(Command::kResume, in, out);
          if (c.go_to) reject(Command::kGoto, in, out);
          reason_ = BrakeReason::kStop;
          enter(Mode::kIdle, in, out);
          break;
        }
        if (c.go_to) {
          if (in.goto_allowed) {  // e.g. away from the obstacle: a new move
            target_m_ = c.target_m;
            reason_ = BrakeReason::kNone;
            enter(Mode::kMoving, in, out);
            break;
          }
          reject(Command::kGoto, in, out, in.goto_refusal.why, in.goto_refusal.value,
                 in.goto_refusal.value2);
        }
        if (in.path_clear && (s_.auto_resume || c.resume)) {
          reason_ = BrakeReason::kNone;
          enter(Mode::kMoving, in, out);
        } else if (c.resume) {
          reject(Command::kResume, in, out, in.path_refusal.why, in.path_refusal.value,
                 in.path_refusal.value2);
        }
        break;
      }

      case Mode::kFault:
      case Mode::kEstop:
        if (c.go_to) reject(Command::kGoto, in, out, Refusal::kLatched);
        if (c.stop) reject(Command::kStop, in, out, Refusal::kLatched);
        if (c.resume) reject(Command::kResume, in, out, Refusal::kLatched);
        if (c.reset) {
          if (!in.at_rest) {
            reject(Command::kReset, in, out, Refusal::kNotAtRest);
          } else if (mode_ == Mode::kFault && in.fault) {
            reject(Command::kReset, in, out, Refusal::kFaultPresent);
          } else if (in.fault) {  // reset of an e-stop while a fault is present
            reason_ = BrakeReason::kFault;
            enter(Mode::kFault, in, out);
          } else {
            reason_ = BrakeReason::kNone;
            has_target_ = false;
            enter(Mode::kIdle, in, out);
          }
        }
        break;
    }
  }

  out.mode = mode_;
  out.reason = reason_;
  out.has_target = has_target_;
  out.target_m = target_m_;
  switch (mode_) {
    case Mode::kIdle:
      out.actuation = Actuation::kHold;
      break;
    case Mode::kMoving:
      out.actuation = Actuation::kNominal;
      break;
    default:
      out.actuation = Actuation::kBraking;
      break;
  }
}

}  // namespace craned::safety
