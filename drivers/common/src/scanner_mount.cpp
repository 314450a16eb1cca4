#include "craned/drivers/scanner_mount.hpp"

#include <numbers>

#include "craned/config/config_reader.hpp"

namespace craned::drivers {

ScannerMount read_scanner_mount(config::MapReader& r) {
  using config::Range;
  ScannerMount m;
  m.x_offset_m = r.number_or("x_offset_m", 0.0, Range::closed(-100.0, 100.0));
  m.y_offset_m = r.number_or("y_offset_m", 0.0, Range::closed(-100.0, 100.0));
  m.yaw_rad =
      r.number_or("yaw_rad", 0.0, Range::closed(-2.0 * std::numbers::pi, 2.0 * std::numbers::pi));
  return m;
}

}  // namespace craned::drivers
