// One braking manoeuvre simulated on the nonlinear plant with its drive
// (DrivenPlant, plant.hpp): the braking decision is at t = 0 with the trolley
// at x = 0; the controller is started with the initial state and stepped
// once per period T, its command (a force, or the drive's speed setpoint)
// held over the period, the plant integrated by RK4 in 1 ms ticks.
// Used by crane-brake, the controller tests and the offline learning of the
// safe distance. Offline only (allocates the trajectory); never in the
// real-time cycle. No clock inside: timing of step() is measured only when
// the caller passes one.
#pragma once

#include <vector>

#include "craned/controllers/controller.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

struct BrakingSimOptions {
  double duration_s = 20.0;
  /// The trolley counts as stopped while |v| <= this, m/s.
  double stop_velocity_mps = 0.001;
  /// Keep one sample per period in BrakingResult::trajectory.
  bool record_trajectory = false;
  /// Optional monotonic clock in microseconds; when set, each step() is timed.
  double (*clock_us)() = nullptr;
};

struct BrakingSample {
  double t_s = 0.0;
  State state = State::Zero();  ///< at t_s, x relative to the braking point
  double command = 0.0;         ///< held over [t_s, t_s + T): N or m/s (Controller::command_kind())
  double force_n = 0.0;         ///< the force on the trolley in the first tick after t_s
};

/// Distances are measured in the braking direction (the sign of v0; +x when
/// v0 = 0) from the trolley position at the braking decision.
struct BrakingResult {
  double trolley_distance_m = 0.0;  ///< trolley position at the end of the run
  double payload_reach_m = 0.0;     ///< max of x + l sin(theta) over the run (1 ms resolution)
  bool stopped = false;             ///< |v| <= stop_velocity from some time to the end
  double stop_time_s =
      0.0;  ///< first time after which |v| stays <= stop_velocity (duration if never)
  double max_swing_rad = 0.0;       ///< max |theta| over the run (1 ms resolution)
  double max_speed_mps = 0.0;       ///< max |v| over the run (1 ms resolution)
  double residual_swing_rad = 0.0;  ///< max |theta| after stop_time_s
  double max_force_n = 0.0;         ///< max |F| on the trolley (the drive's force)
  double max_accel_mps2 = 0.0;      ///< max |trolley acceleration| (1 ms resolution)
  /// With a monitored ramp (Controller::speed_ramp()): the largest |v| - ramp
  /// limit over the run (<= 0: never above the ramp); 0 without one.
  double ramp_excess_mps = 0.0;
  SpeedRamp ramp;             ///< the controller's ramp after start()
  int failed_steps = 0;       ///< steps whose StepInfo::ok was false
  double solve_us_p50 = 0.0;  ///< step() time percentiles (0 without a clock)
  double solve_us_p99 = 0.0;
  double solve_us_max = 0.0;
  std::vector<BrakingSample> trajectory;  ///< when record_trajectory
};

/// Simulates one braking from `initial` (its x is taken as the braking point).
BrakingResult simulate_braking(const CraneParams& crane, Controller& controller,
                               const State& initial, const BrakingSimOptions& options = {});

}  // namespace craned
