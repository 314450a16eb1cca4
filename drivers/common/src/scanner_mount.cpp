#include "craned/drivers/scanner_mount.hpp"

#include <numbers>

#include "craned/config/config_reader.hpp"

namespace craned::drivers {

ScannerMount read_scanner_mount(config::MapReader& r) {
  using config::Range;
  ScannerMount m;
  m.x_offset_m = r.number("x_offset_m", Range::closed(-100.0, 100.0));
  m.y_offset_m = r.number("y_offset_m", Range::closed(-100.0, 100.0));
  m.yaw_rad = r.number("yaw_rad", Range::closed(-2.0 * std::numbers::pi, 2.0 * std::numbers::pi));
  r.finish();
  return m;
}

void refuse_scanner_mount_keys(const config::MapReader& section, const std::string& where) {
  for (const char* key : kScannerMountKeys) {
    if (section.has(key)) {
      section.fail(key, std::string("the scanner's mounting pose is configured once, as ") + where +
                            " (used by the driver and the perception alike); remove it here");
    }
  }
}

}  // namespace craned::drivers
