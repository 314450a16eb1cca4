// One positioning move simulated on the nonlinear plant with its drive
// (DrivenPlant, plant.hpp), as
// crane-move runs it: the GOTO is at t = 0 with the trolley at x = 0 in any
// state (at rest, or moving and swinging: a new GOTO while moving); the
// controller is given the target, started, and stepped once per period T,
// its command (force or speed setpoint) held over the period, the plant
// integrated by RK4 in 1 ms ticks.
//
// Arrival (issue 17): within position_tolerance_m of the target, |v| <
// velocity_tolerance_mps and |theta| < swing_tolerance_rad, and staying so:
// arrive_time_s is the start of the last stretch of samples inside all three
// tolerances, and it counts only once that stretch has lasted settle_s (the
// run ends then). residual_swing_rad is the largest |theta| over that
// stretch, i.e. over the settle_s after arrival.
// Offline only (allocates); no clock inside unless the caller passes one.
#pragma once

#include <vector>

#include "craned/controllers/braking_sim.hpp"
#include "craned/controllers/controller.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

struct MoveSimOptions {
  /// Longest run, s; <= 0: |distance| / v_max + 40 s.
  double max_duration_s = 0.0;
  double settle_s = 5.0;  ///< arrival must hold this long
  double position_tolerance_m = 0.005;
  double velocity_tolerance_mps = 0.002;
  double swing_tolerance_rad = 0.002;
  /// Travel limits passed to the controller (set_travel_limits), m.
  double x_min_m = -1e4;
  double x_max_m = 1e4;
  bool record_trajectory = false;
  /// Optional monotonic clock in microseconds; when set, each step() is timed.
  double (*clock_us)() = nullptr;
};

struct MoveSimResult {
  bool arrived = false;
  double arrive_time_s = 0.0;       ///< see above (0 when not arrived)
  double duration_s = 0.0;          ///< simulated time
  double max_swing_rad = 0.0;       ///< max |theta| over the run (1 ms resolution)
  double residual_swing_rad = 0.0;  ///< max |theta| over the settle_s after arrival
  double max_speed_mps = 0.0;       ///< max |v| over the run
  double max_force_n = 0.0;         ///< max |F| on the trolley (the drive's force)
  double overshoot_m = 0.0;         ///< max of (x - target) in the move direction, >= 0
  State final_state = State::Zero();
  int failed_steps = 0;       ///< steps whose StepInfo::ok was false
  double solve_us_p50 = 0.0;  ///< step() time percentiles (0 without a clock)
  double solve_us_p99 = 0.0;
  double solve_us_max = 0.0;
  std::vector<BrakingSample> trajectory;  ///< one sample per period, when record_trajectory
};

/// Simulates the move by `distance_m` (signed) from `initial` (its x is taken as 0).
MoveSimResult simulate_move(const CraneParams& crane, NominalController& controller,
                            const State& initial, double distance_m,
                            const MoveSimOptions& options = {});

}  // namespace craned
