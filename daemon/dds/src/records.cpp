#include "craned/dds/records.hpp"

namespace craned::dds {

const char* to_string(Mode mode) noexcept {
  switch (mode) {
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

const char* to_string(EventKind kind) noexcept {
  switch (kind) {
    case EventKind::kInfo:
      return "INFO";
    case EventKind::kStarted:
      return "STARTED";
    case EventKind::kStopping:
      return "STOPPING";
    case EventKind::kModeChange:
      return "MODE_CHANGE";
    case EventKind::kFault:
      return "FAULT";
    case EventKind::kFaultInputsClear:
      return "FAULT_INPUTS_CLEAR";
    case EventKind::kBrakeDecision:
      return "BRAKE_DECISION";
    case EventKind::kUnavoidable:
      return "UNAVOIDABLE";
    case EventKind::kCommandApplied:
      return "COMMAND_APPLIED";
    case EventKind::kCommandRejected:
      return "COMMAND_REJECTED";
    case EventKind::kOverrun:
      return "OVERRUN";
    case EventKind::kCommandRefused:
      return "COMMAND_REFUSED";
    case EventKind::kStopReport:
      return "STOP_REPORT";
    case EventKind::kStopShort:
      return "STOP_SHORT";
    case EventKind::kStopLate:
      return "STOP_LATE";
    case EventKind::kStopHistoryError:
      return "STOP_HISTORY_ERROR";
    case EventKind::kCraneIdConflict:
      return "CRANE_ID_CONFLICT";
  }
  return "?";
}

const char* to_string(CommandKind kind) noexcept {
  switch (kind) {
    case CommandKind::kGoto:
      return "GOTO";
    case CommandKind::kStop:
      return "STOP";
    case CommandKind::kResume:
      return "RESUME";
    case CommandKind::kEstop:
      return "ESTOP";
    case CommandKind::kReset:
      return "RESET";
    case CommandKind::kResetStopMargins:
      return "RESET_STOP_MARGINS";
    case CommandKind::kHome:
      return "HOME";
  }
  return "?";
}

}  // namespace craned::dds
