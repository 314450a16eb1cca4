// Everything the control loop drives, built from a DaemonConfig at start-up:
// the drivers (built-in or plugin, configured but NOT activated: nothing
// moves and the drive is not enabled), the simulated world when a driver is
// "sim", the obstacle detector and the SafetyCycle (controllers and the
// learned safe-distance model, fingerprints checked).
//
// build_system() is the second half of `craned --check-config`: a driver
// type that is not built in, a plugin that cannot be loaded, bad driver
// parameters or a learned model for another crane are config::ConfigError
// naming the key path and line, and so is a perception.look_ahead_m shorter
// than the largest danger zone the model can produce. It starts no thread and opens no device
// beyond what a driver's configure() does.
//
// Threads: start-up only.
#pragma once

#include <memory>
#include <vector>

#include "craned/daemon/daemon_config.hpp"
#include "craned/drivers/registry.hpp"
#include "craned/drivers/sim/world.hpp"
#include "craned/perception/obstacle_detector.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace craned::daemon {

struct DaemonSystem {
  std::shared_ptr<drivers::sim::SimWorld> world;  ///< null unless the config has `world:`
  drivers::DriverPtr<drivers::SwingAngleSensor> swing_sensor;
  /// One per drivers.range_scanners entry, in its order, each with its own
  /// detector (the shared perception settings and that scanner's mount).
  std::vector<drivers::DriverPtr<drivers::RangeScanner>> range_scanners;
  drivers::DriverPtr<drivers::TrolleyDrive> trolley_drive;
  /// The hoist's rope length input (hoist.sensor); null without it.
  drivers::DriverPtr<drivers::RopeLengthSensor> rope_length_sensor;
  std::vector<std::unique_ptr<perception::ObstacleDetector>> detectors;
  std::unique_ptr<safety::SafetyCycle> safety;
};

/// Throws config::ConfigError (with file:line:key) for every problem.
DaemonSystem build_system(const DaemonConfig& config);

/// The longest danger zone L the loaded model can produce: every speed up to
/// crane.v_max_mps and every phase of a swing at theta_max, for a standing
/// obstacle.
double largest_zone_m(const DaemonConfig& config, const safety::SafetyCycle& cycle);
/// perception.look_ahead_m >= largest_zone_m + max(supervisor.clear_hysteresis_m,
/// two cycles at v_max); else config::ConfigError naming the field and value
/// (build_system() calls it).
void check_look_ahead(const DaemonConfig& config, const safety::SafetyCycle& cycle);

/// The payload envelope of the detector: the safe_distance section's w, h, K.
perception::PayloadEnvelope payload_envelope(const DaemonConfig& config);

}  // namespace craned::daemon
