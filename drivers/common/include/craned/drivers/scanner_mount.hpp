// Where a range scanner sits on the trolley, and the change of frame from
// the scanner's own frame to crane coordinates. Configured ONCE, with the
// scanner's entry in the daemon's configuration:
//
//   drivers:
//     range_scanners:         # a list: one entry per scanner
//       - name: front         # required, unique
//         type: sim | sick_cola | plugin: ...
//         mount:              # required, every key required
//           x_offset_m: 0.0   # scanner origin ahead of the trolley reference point (+x, along the
//           rail) y_offset_m: 0.0   # scanner origin to the left of the rail axis (+y, lateral)
//           yaw_rad:    0.0   # scanner x axis relative to +x, counter-clockwise
//         parameters: {...}
//
// The perception uses it to place each return in crane coordinates, and the
// simulated lidar (driver type sim) casts its rays from it; the drivers
// themselves report ranges in the scanner's own frame. Neither perception:
// nor a driver's parameters may give the pose again (an error naming the
// key). Several scanners (one at each end of the trolley) each carry their
// own mount in their entry.
//
// Crane coordinates: x along the rail relative to the trolley (the direction
// of positive trolley velocity), y lateral; both in metres.
//
// Threads: read_scanner_mount() at start-up; to_crane() is RT (pure arithmetic).
#pragma once

#include <cmath>
#include <string>

namespace craned::config {
class MapReader;
}

namespace craned::drivers {

struct ScannerMount {
  double x_offset_m = 0.0;
  double y_offset_m = 0.0;
  double yaw_rad = 0.0;

  /// A point at (px, py) in the scanner frame, in crane coordinates.
  void to_crane(double px, double py, double& x_m, double& y_m) const {
    const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
    x_m = x_offset_m + c * px - s * py;
    y_m = y_offset_m + s * px + c * py;
  }
};

/// Reads a `mount:` mapping strictly: x_offset_m, y_offset_m, yaw_rad, each
/// required (yaw in [-2 pi, 2 pi], offsets within +-100 m); calls finish().
ScannerMount read_scanner_mount(config::MapReader& mount_section);

/// The keys of a mount, for readers that must refuse them elsewhere.
inline constexpr const char* kScannerMountKeys[] = {"x_offset_m", "y_offset_m", "yaw_rad"};

/// Throws a ConfigError when `section` gives one of the mount's keys: the pose
/// is configured once, as `where` (e.g. "drivers.range_scanners[i].mount").
void refuse_scanner_mount_keys(const config::MapReader& section, const std::string& where);

}  // namespace craned::drivers
