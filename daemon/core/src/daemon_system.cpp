#include "craned/daemon/daemon_system.hpp"

#include "craned/drivers/builtin.hpp"
#include "craned/drivers/sim/lidar.hpp"
#include "craned/safety/offline/learned_model_io.hpp"

namespace craned::daemon {
namespace {

[[noreturn]] void fail(const DriverSpec& spec, const std::string& message) {
  const std::string key = spec.key_path + (spec.plugin_path.empty() ? ".type" : ".plugin");
  throw config::ConfigError(
      key, spec.line, spec.source + ":" + std::to_string(spec.line) + ": " + key + ": " + message);
}

template <typename T, typename Make, typename Load>
drivers::DriverPtr<T> make_driver(const DriverSpec& spec, Make make_builtin, Load load_plugin) {
  drivers::DriverPtr<T> driver;
  try {
    driver = spec.plugin_path.empty() ? make_builtin(spec.type) : load_plugin(spec.plugin_path);
  } catch (const drivers::DriverLoadError& e) {
    fail(spec, e.what());
  }
  driver->configure(spec.parameters);  // throws config::ConfigError naming the parameter
  return driver;
}

}  // namespace

perception::PayloadEnvelope payload_envelope(const DaemonConfig& c) {
  perception::PayloadEnvelope p;
  p.width_m = c.safety.safe_distance.payload_width_m;
  p.height_m = c.safety.safe_distance.payload_height_m;
  p.expansion_k = c.safety.safe_distance.expansion_k;
  return p;
}

DaemonSystem build_system(const DaemonConfig& c) {
  DaemonSystem s;
  if (c.world) s.world = std::make_shared<drivers::sim::SimWorld>(c.crane, *c.world);

  drivers::DriverRegistry registry;
  drivers::register_builtin_drivers(registry, s.world, c.loop.period_s);
  const DriversConfig& d = c.drivers;
  s.swing_sensor = make_driver<drivers::SwingAngleSensor>(
      d.swing_sensor, [&](const std::string& t) { return registry.make_swing_sensor(t); },
      &drivers::DriverRegistry::load_swing_sensor);
  s.range_scanner = make_driver<drivers::RangeScanner>(
      d.range_scanner, [&](const std::string& t) { return registry.make_range_scanner(t); },
      &drivers::DriverRegistry::load_range_scanner);
  if (d.range_scanner.is_sim()) {
    // The simulated scanner sits where the configuration says the scanner is.
    auto* lidar = dynamic_cast<drivers::sim::SimLidar*>(s.range_scanner.get());
    if (lidar != nullptr && d.range_scanner.mount) lidar->set_mount(*d.range_scanner.mount);
  }
  s.trolley_drive = make_driver<drivers::TrolleyDrive>(
      d.trolley_drive, [&](const std::string& t) { return registry.make_trolley_drive(t); },
      &drivers::DriverRegistry::load_trolley_drive);

  s.detector =
      std::make_unique<perception::ObstacleDetector>(c.crane, payload_envelope(c), c.perception);
  // Loads safe_distance.file and checks that it was learned for this crane
  // and these controllers (config::ConfigError naming both fingerprints).
  try {
    s.safety = safety::load_safety_cycle(c.crane, c.controllers, c.normal_kind, c.braking_kind,
                                           c.safety);
  } catch (const std::exception& e) {
    const int line = c.safe_distance_file_line;
    throw config::ConfigError(
        "safe_distance.file", line,
        c.file + ":" + std::to_string(line) + ": safe_distance.file: " + e.what());
  }
  return s;
}

}  // namespace craned::daemon
