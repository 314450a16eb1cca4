// Strict reader of the safety settings that the daemon's configuration and
// every scenario file embed (errors name file:line:key and the value):
//
//   safe_distance:
//     model: state             # velocity (the paper's x_d(v)) | state (x_d(v, theta, theta_dot))
//     file: safe-distance.yaml # learned by crane-learn; relative to the folder of this file
//     payload_width_m: 0.1     # w
//     payload_height_m: 0.1    # h
//     expansion_k: 0.8         # K
//     sensor_latency_s: 0.0    # from the lidar's stamp to the cycle, added to the zone
//     tracker:                 # optional; the defaults are shown
//       alpha: 0.5
//       beta: 0.1
//       gate_m: 0.3
//       reacquire_count: 2
//       coast_time_s: 0.25
//       max_speed_mps: 2.0
//   supervisor:
//     auto_resume: false       # HOLDING -> MOVING without a resume command
//     clear_hysteresis_m: 0.2  # clear = no obstacle or d > L + this ...
//     clear_time_s: 2.0        # ... for this long
//     rest_velocity_mps: 0.002 # optional: at rest below this speed ...
//     rest_swing_rad: 0.001    # optional: ... and this swing amplitude
//
// Threads: start-up only.
#pragma once

#include <optional>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/safety/obstacle_tracker.hpp"
#include "craned/safety/rest_criterion.hpp"
#include "craned/safety/supervisor.hpp"

namespace craned::safety {

enum class PredictorKind { kVelocity, kState };
const char* to_string(PredictorKind k);

/// The speed estimate's noise at cruise that must not be an envelope exit (m/s).
inline constexpr double kDefaultEnvelopeSpeedToleranceMps = 0.002;

struct SafeDistanceSettings {
  PredictorKind model = PredictorKind::kState;
  std::string file;  ///< resolved path of the learned model
  double payload_width_m = 0.1;
  double payload_height_m = 0.1;
  double expansion_k = 0.8;
  double sensor_latency_s = 0.0;
  /// State model: a speed this far beyond the learned envelope's box is
  /// still inside, predicted by extrapolation (StatePredictor::set_speed_tolerance).
  /// Unset: kDefaultEnvelopeSpeedToleranceMps or a quarter of the model's
  /// speed node spacing, the smaller; set: refused above that quarter.
  std::optional<double> envelope_speed_tolerance_mps;
  TrackerSettings tracker;
};

struct SafetySettings {
  SafeDistanceSettings safe_distance;
  SupervisorSettings supervisor;
  RestCriterion rest;
};

/// Reads the `safe_distance:` mapping; a relative `file` is resolved against
/// `base_dir` (the folder of the configuration file; "" = as written).
SafeDistanceSettings read_safe_distance_settings(config::MapReader& section,
                                                 const std::string& base_dir);
/// Reads the `supervisor:` mapping (supervisor settings and the rest criterion).
void read_supervisor_settings(config::MapReader& section, SupervisorSettings& supervisor,
                              RestCriterion& rest);
/// Reads both sections from a root mapping (does not call root.finish()).
SafetySettings read_safety_settings(config::MapReader& root, const std::string& base_dir);

/// The folder of a file path ("" for a bare name), for base_dir.
std::string folder_of(const std::string& file);
/// `path` if absolute or base_dir is empty, else base_dir/path.
std::string resolve_path(const std::string& base_dir, const std::string& path);

}  // namespace craned::safety
