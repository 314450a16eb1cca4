#include "craned/daemon/daemon_system.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "craned/drivers/builtin.hpp"
#include "craned/drivers/sim/lidar.hpp"
#include "craned/safety/danger_zone.hpp"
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
  for (const DriverSpec& spec : d.range_scanners) {
    auto scanner = make_driver<drivers::RangeScanner>(
        spec, [&](const std::string& t) { return registry.make_range_scanner(t); },
        &drivers::DriverRegistry::load_range_scanner);
    if (spec.is_sim()) {
      // The simulated scanner sits where the configuration says the scanner is.
      auto* lidar = dynamic_cast<drivers::sim::SimLidar*>(scanner.get());
      if (lidar != nullptr && spec.mount) lidar->set_mount(*spec.mount);
    }
    perception::ObstacleDetectorConfig pc = c.perception;
    pc.mount = spec.mount.value_or(drivers::ScannerMount{});  // its pose, configured once
    s.detectors.push_back(
        std::make_unique<perception::ObstacleDetector>(c.crane, payload_envelope(c), pc));
    s.range_scanners.push_back(std::move(scanner));
  }
  s.trolley_drive = make_driver<drivers::TrolleyDrive>(
      d.trolley_drive, [&](const std::string& t) { return registry.make_trolley_drive(t); },
      &drivers::DriverRegistry::load_trolley_drive);
  if (c.homing.required()) {
    const drivers::Result r = s.trolley_drive->configure_homing(c.homing.drive);
    if (!r.ok) {
      throw config::ConfigError(
          "homing.method", 0,
          c.file + ": homing.method: drive: " + r.message + " (" +
              (d.trolley_drive.plugin_path.empty() ? "type " + d.trolley_drive.type
                                                   : "plugin " + d.trolley_drive.plugin_path) +
              ")");
    }
  }
  if (d.rope_length_sensor) {
    s.rope_length_sensor = make_driver<drivers::RopeLengthSensor>(
        *d.rope_length_sensor,
        [&](const std::string& t) { return registry.make_rope_length_sensor(t); },
        &drivers::DriverRegistry::load_rope_length_sensor);
  }

  // Loads safe_distance.file and checks that it was learned for this crane
  // and these controllers (config::ConfigError naming both fingerprints).
  try {
    s.safety =
        safety::load_safety_cycle(c.crane, c.controllers, c.normal_kind, c.braking_kind, c.safety);
  } catch (const std::exception& e) {
    const int line = c.safe_distance_file_line;
    throw config::ConfigError(
        "safe_distance.file", line,
        c.file + ":" + std::to_string(line) + ": safe_distance.file: " + e.what());
  }
  // The nominal controller keeps inside the rails' travel limits (the same
  // limits GOTO targets are checked against; ConfigReader ensured x_min < x_max).
  s.safety->set_travel_limits(c.travel.x_min_m, c.travel.x_max_m);
  check_look_ahead(c, *s.safety);
  return s;
}

double largest_zone_m(const DaemonConfig& c, const safety::SafetyCycle& cycle) {
  const CraneParams& crane = c.crane;
  const safety::SafeDistanceSettings& sd = c.safety.safe_distance;
  safety::ZoneSettings z;
  z.payload_width_m = sd.payload_width_m;
  z.payload_height_m = sd.payload_height_m;
  z.expansion_k = sd.expansion_k;
  z.period_s = crane.period_s;
  z.sensor_latency_s = sd.sensor_latency_s;
  z.rope_length_m = crane.rope_length_m;
  const safety::DangerZone zone(z);
  // Every speed up to v_max, every phase of a swing at the limit theta_max
  // (a standing obstacle: the closing speed of a moving one comes on top).
  const double omega = std::sqrt(crane.gravity_mps2 / crane.rope_length_m);
  double largest = 0.0;
  constexpr int kSpeeds = 61, kPhases = 32;
  for (int i = 0; i < kSpeeds; ++i) {
    const double v = crane.v_max_mps * i / (kSpeeds - 1);
    for (int k = 0; k < kPhases; ++k) {
      const double phase = 2.0 * M_PI * k / kPhases;
      const double theta = crane.theta_max_rad * std::cos(phase);
      const double theta_dot = -crane.theta_max_rad * omega * std::sin(phase);
      const double x_d = sd.model == safety::PredictorKind::kState && cycle.model().state
                             ? cycle.model().state->predict(v, theta, theta_dot).reach_m
                             : cycle.model().velocity.predict(v);
      largest = std::max(largest, zone.compute(x_d, theta, v).length_m);
    }
  }
  return largest;
}

void check_look_ahead(const DaemonConfig& c, const safety::SafetyCycle& cycle) {
  const double zone_m = largest_zone_m(c, cycle);
  // The obstacle must be seen before the zone reaches it, with room for
  // the hysteresis of clearing and two cycles of travel at full speed.
  const double margin_m =
      std::max(c.safety.supervisor.clear_hysteresis_m, 2.0 * c.crane.v_max_mps * c.crane.period_s);
  const double look_ahead_m = c.perception.look_ahead_m;
  if (look_ahead_m < zone_m + margin_m) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%s:%d: perception.look_ahead_m: = %g m is shorter than the largest danger zone "
                  "the learned model can produce (%.3f m, up to v_max %g m/s with a swing of "
                  "theta_max %g rad) plus a margin of %.3f m: at least %.3f m",
                  c.file.c_str(), c.look_ahead_line, look_ahead_m, zone_m, c.crane.v_max_mps,
                  c.crane.theta_max_rad, margin_m, zone_m + margin_m);
    throw config::ConfigError("perception.look_ahead_m", c.look_ahead_line, buf);
  }
}

}  // namespace craned::daemon
