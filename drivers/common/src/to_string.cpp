#include "craned/drivers/registry.hpp"
#include "craned/drivers/types.hpp"

namespace craned::drivers {

const char* to_string(DriveState s) {
  switch (s) {
    case DriveState::kDisabled:
      return "disabled";
    case DriveState::kEnabling:
      return "enabling";
    case DriveState::kEnabled:
      return "enabled";
    case DriveState::kQuickStop:
      return "quick_stop";
    case DriveState::kFault:
      return "fault";
  }
  return "unknown";
}

const char* to_string(DriveHoming h) {
  switch (h) {
    case DriveHoming::kIdle:
      return "idle";
    case DriveHoming::kRunning:
      return "running";
    case DriveHoming::kAttained:
      return "attained";
    case DriveHoming::kError:
      return "error";
  }
  return "unknown";
}

const char* to_string(DriverKind kind) {
  switch (kind) {
    case DriverKind::kSwingSensor:
      return "swing_sensor";
    case DriverKind::kRangeScanner:
      return "range_scanner";
    case DriverKind::kTrolleyDrive:
      return "trolley_drive";
    case DriverKind::kRopeLengthSensor:
      return "rope_length_sensor";
  }
  return "unknown";
}

std::optional<DriverKind> parse_driver_kind(std::string_view text) {
  for (DriverKind k : {DriverKind::kSwingSensor, DriverKind::kRangeScanner,
                       DriverKind::kTrolleyDrive, DriverKind::kRopeLengthSensor}) {
    if (text == to_string(k)) return k;
  }
  return std::nullopt;
}

}  // namespace craned::drivers
