// A closed-loop scenario in simulated time: the NONLINEAR plant, an ideal
// 1-D lidar on the world of craned's one world schema (optional Gaussian
// noise with a seed and a latency) and SafetyCycle, stepped once per period T.
// Used by crane-scenario, the scenario tests and the daemon's sim-clock test
// (which compares its loop against run_scenario).
//
// Scenario file (config/scenarios/*.yaml; strict, errors name file:line:key):
//
//   scenario:
//     name: paper-sim
//     crane_config: ../crane.yaml   # THE crane file (crane_file.hpp), relative to this file;
//                                   # crane: or a controller section here is an error
//     normal: mpc                   # mpc | ua
//     braking: optimal              # optimal | paper | ua
//     initial_position_m: 0.0
//     target_m: 1.8                 # goto issued at goto_time_s
//     goto_time_s: 0.0              # optional, default 0
//     duration_s: 15.0
//     sensor:                       # optional
//       noise_m: 0.0                # standard deviation of the measured distance
//       seed: 1
//       latency_s: 0.0              # rounded to whole periods
//   world:                          # optional: the one world schema, the layout keys of
//     obstacles:                    # craned/world/world_layout.hpp (hall, obstacles); the
//       - name: person              # sim-only keys (tick_s, history_s, initial_state) are
//         shape: box                # unknown here: the runner integrates at its own step and
//         x_m: 1.4                  # starts at scenario.initial_position_m
//         y_m: 0.0                  # the CENTRE: this person's face is at 1.4 - 0.4 / 2 = 1.2 m
//         width_m: 0.4
//         length_m: 0.4
//   safe_distance: {...}            # safety_config.hpp; `file` relative to this file
//   supervisor: {...}
//
// The ideal lidar measures, from the trolley's x, the nearest near face
// (world::Obstacle::x_near_at: a box's centre - length_m / 2) of the obstacles
// present in the payload's lane |y| <= h (1 + K) / 2 and not wholly behind
// the trolley (world::WorldLayout::nearest_face_ahead); walls are not
// obstacles. The same world file read by craned's sim drivers or sick-sim
// puts the same obstacle at the same place (tests/world/).
//
// Threads: offline (allocates the trace).
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "craned/controllers/controllers_config.hpp"
#include "craned/json/json.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/safety_config.hpp"
#include "craned/safety/supervisor.hpp"
#include "craned/world/world_layout.hpp"

namespace craned::safety {

struct ScenarioSpec {
  std::string file;  ///< where it was read from
  std::string name;
  std::string crane_config;  ///< the crane file, resolved path
  std::string normal_kind = "mpc";
  std::string braking_kind = "optimal";
  double initial_position_m = 0.0;
  double target_m = 0.0;
  double goto_time_s = 0.0;
  double duration_s = 10.0;
  world::WorldLayout world;  ///< the `world:` section (obstacles, optional hall)
  double sensor_noise_m = 0.0;
  std::uint64_t sensor_seed = 1;
  double sensor_latency_s = 0.0;
  SafetySettings safety;
};

/// Reads a scenario file strictly (and the crane file it names).
ScenarioSpec load_scenario(const std::string& file);

/// The half-width of the lane the ideal lidar watches: h (1 + K) / 2.
double lane_half_width_m(const ScenarioSpec& spec);
/// Times on the period grid (k T + j T / 10) are inexact by this much at
/// most: an obstacle that appears at t is seen from the grid time nearest t.
inline constexpr double kScenarioTimeTolerance_s = 1e-9;

struct TraceRow {
  double t_s = 0.0;
  State state = State::Zero();
  double force_n = 0.0;
  Mode mode = Mode::kIdle;
  double zone_length_m = 0.0;
  double x_d_m = 0.0;
  bool obstacle_present = false;       ///< tracked by the cycle
  double obstacle_distance_m = 0.0;    ///< filtered
  double obstacle_velocity_mps = 0.0;  ///< filtered
  double true_distance_m =
      std::numeric_limits<double>::quiet_NaN();  ///< nearest face in the lane - x
  double v_rel_mps = 0.0;
  double payload_front_m = 0.0;  ///< x + l sin(theta) + w(1+K)/2
};

/// Figures of one run; NaN where a figure does not apply (no braking).
struct ScenarioSummary {
  double brake_time_s = std::numeric_limits<double>::quiet_NaN();        ///< first braking decision
  double brake_velocity_mps = std::numeric_limits<double>::quiet_NaN();  ///< v at that cycle
  double zone_length_m = std::numeric_limits<double>::quiet_NaN();       ///< L at that cycle
  double stop_position_m =
      std::numeric_limits<double>::quiet_NaN();  ///< x at rest after braking (else at the end)
  double min_clearance_m =
      std::numeric_limits<double>::infinity();  ///< obstacle face - expanded payload front edge
  bool collision = false;                       ///< min_clearance_m < 0
  double max_swing_rad = 0.0;
  double max_swing_braking_rad = 0.0;                             ///< from the decision to rest
  double stop_time_s = std::numeric_limits<double>::quiet_NaN();  ///< decision to rest
  int unavoidable_events = 0;
  double impact_speed_mps =
      std::numeric_limits<double>::quiet_NaN();  ///< of the first unavoidable event
  Mode final_mode = Mode::kIdle;
};

struct ScenarioResult {
  ScenarioSummary summary;
  std::vector<TraceRow> trace;  ///< one row per period
  std::vector<Event> events;    ///< every supervisor event, in order
};

/// Runs with given crane, controllers and model (tests, the daemon's check).
ScenarioResult run_scenario(const ScenarioSpec& spec, const CraneParams& crane,
                            std::shared_ptr<const ControllersConfig> controllers,
                            const LearnedModel& model);
/// Loads the crane config and the learned model named by the spec (fingerprints checked).
ScenarioResult run_scenario(const ScenarioSpec& spec);

/// The summary as one JSON object with exactly the keys brake_time_s,
/// brake_velocity_mps, zone_length_m, stop_position_m, min_clearance_m,
/// collision, max_swing_rad, max_swing_braking_rad, stop_time_s (NaN -> null).
json::Json summary_object(const ScenarioSummary& s);
/// json::dump(summary_object(s)).
std::string summary_json(const ScenarioSummary& s);
/// The trace as CSV with a header line.
std::string trace_csv(const ScenarioResult& r);

}  // namespace craned::safety
