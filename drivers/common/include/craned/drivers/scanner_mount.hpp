// Where the range scanner sits on the trolley, and the change of frame from
// the scanner's own frame to crane coordinates. Shared by the simulated lidar
// (the true pose) and the perception (the calibrated pose), which read the same
// three keys from their own configuration mappings:
//
//   x_offset_m: 0.0   # scanner origin ahead of the trolley reference point (+x, along the rail)
//   y_offset_m: 0.0   # scanner origin to the left of the rail axis (+y, lateral)
//   yaw_rad:    0.0   # scanner x axis relative to +x, counter-clockwise
//
// Crane coordinates: x along the rail relative to the trolley (the direction
// of positive trolley velocity), y lateral; both in metres.
//
// Threads: read_scanner_mount() at start-up; to_crane() is RT (pure arithmetic).
#pragma once

#include <cmath>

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

/// Reads x_offset_m, y_offset_m, yaw_rad (each optional, default 0; yaw in
/// [-2 pi, 2 pi], offsets within +-100 m) from `section`. Does not call
/// finish(): the caller's mapping has other keys too.
ScannerMount read_scanner_mount(config::MapReader& section);

}  // namespace craned::drivers
