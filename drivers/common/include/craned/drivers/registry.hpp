// Which driver serves which device: the DriverRegistry turns a (kind, type)
// pair from the configuration into a driver object.
//
//   kind: "swing_sensor" | "range_scanner" | "trolley_drive" | "rope_length_sensor"
//   type: the name of a built-in driver ("sim", "canopen_cia402", ...), filled
//         in by craned::drivers::register_builtin_drivers() (craned_drivers_builtin)
//
// Built-in drivers are an explicit table (no self-registering static
// objects). Out-of-tree drivers are shared objects loaded with
// dlopen(path, RTLD_NOW | RTLD_LOCAL) that export the two symbols of
// craned/drivers/plugin.hpp. The shared object stays loaded as long as any
// driver made from it lives: the DriverPtr's deleter holds a reference to it.
//
// Threads: start-up and shut-down only (allocates, may throw). Nothing here
// runs in the real-time cycle.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "craned/drivers/driver.hpp"
#include "craned/drivers/rope_length.hpp"

namespace craned::drivers {

enum class DriverKind { kSwingSensor, kRangeScanner, kTrolleyDrive, kRopeLengthSensor };

/// "swing_sensor", "range_scanner", "trolley_drive", "rope_length_sensor" (the
/// hoist: optional, craned.yaml `hoist.sensor`).
const char* to_string(DriverKind kind);
/// The kind named by `text`, or nothing.
std::optional<DriverKind> parse_driver_kind(std::string_view text);

/// Any failure to make a driver: unknown type, plugin that cannot be loaded,
/// lacks a symbol, has another ABI version, or has no driver of that kind.
/// The message names the type or the plugin's path.
class DriverLoadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Deletes a driver, then lets go of the shared object its code lives in (in
/// that order: the driver's destructor is code of that object).
struct DriverDeleter {
  std::shared_ptr<void> library;  ///< null for built-in drivers
  void operator()(Driver* d) noexcept {
    delete d;
    library.reset();
  }
};

template <typename T>
using DriverPtr = std::unique_ptr<T, DriverDeleter>;

/// Wraps a built-in driver (plain unique_ptr) into a DriverPtr.
template <typename T>
DriverPtr<T> adopt_driver(std::unique_ptr<T> p) {
  return DriverPtr<T>(p.release(), DriverDeleter{});
}

class DriverRegistry {
 public:
  using SwingSensorFactory = std::function<std::unique_ptr<SwingAngleSensor>()>;
  using RangeScannerFactory = std::function<std::unique_ptr<RangeScanner>()>;
  using TrolleyDriveFactory = std::function<std::unique_ptr<TrolleyDrive>()>;
  using RopeLengthSensorFactory = std::function<std::unique_ptr<RopeLengthSensor>()>;

  /// Adds a built-in driver. Throws std::invalid_argument when the type is
  /// already in the table for that kind, or the name is empty.
  void add_swing_sensor(const std::string& type, SwingSensorFactory factory);
  void add_range_scanner(const std::string& type, RangeScannerFactory factory);
  void add_trolley_drive(const std::string& type, TrolleyDriveFactory factory);
  void add_rope_length_sensor(const std::string& type, RopeLengthSensorFactory factory);

  bool has(DriverKind kind, const std::string& type) const;
  /// Built-in type names for a kind, sorted.
  std::vector<std::string> types(DriverKind kind) const;

  /// A new, unconfigured built-in driver. Throws DriverLoadError naming the
  /// type and the known ones when `type` is not in the table; exceptions of
  /// the factory itself pass through.
  DriverPtr<SwingAngleSensor> make_swing_sensor(const std::string& type) const;
  DriverPtr<RangeScanner> make_range_scanner(const std::string& type) const;
  DriverPtr<TrolleyDrive> make_trolley_drive(const std::string& type) const;
  DriverPtr<RopeLengthSensor> make_rope_length_sensor(const std::string& type) const;

  /// A new, unconfigured driver from the shared object at `path` (give a path
  /// with a '/', e.g. "/usr/lib/craned/libmy_encoder.so" or "./x.so", so that
  /// dlopen does not search the library path). Throws DriverLoadError.
  static DriverPtr<SwingAngleSensor> load_swing_sensor(const std::string& path);
  static DriverPtr<RangeScanner> load_range_scanner(const std::string& path);
  static DriverPtr<TrolleyDrive> load_trolley_drive(const std::string& path);
  static DriverPtr<RopeLengthSensor> load_rope_length_sensor(const std::string& path);

  /// The untyped loader behind the three above: the driver of `kind` made by
  /// the plugin at `path`, checked to really be of that kind.
  static DriverPtr<Driver> load_plugin(DriverKind kind, const std::string& path);

 private:
  std::map<std::string, SwingSensorFactory> swing_sensors_;
  std::map<std::string, RangeScannerFactory> range_scanners_;
  std::map<std::string, TrolleyDriveFactory> trolley_drives_;
  std::map<std::string, RopeLengthSensorFactory> rope_length_sensors_;
};

}  // namespace craned::drivers
