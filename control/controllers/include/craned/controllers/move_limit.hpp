// The physical limit of positioning: the shortest time in which any
// controller can move the crane by a distance D and leave it at rest there,
// within the force, speed and swing limits (issue 17; the braking limit's
// counterpart, braking_limit.hpp).
//
// On the linearised ZOH model (linear_model.hpp) with one force per period
// T, the largest distance D_max(N) reachable in N periods from `initial`
// with |F| <= F_max, |v_k| <= v_max and |theta_k| <= theta_max at every
// sample k = 1..N and v = theta = theta_dot = 0 at k = N is a linear
// program; so is the smallest, D_min(N). Every distance in [D_min(N),
// D_max(N)] is reachable in N periods (the reachable set is convex), and a
// plan that arrives after N periods still arrives after N + 1 (it waits at
// rest), so the minimum time is N* T with N* the smallest N whose interval
// holds D: found by doubling and bisection on N. Each LP is solved by a
// primal-dual interior-point method (Mehrotra predictor-corrector) on the
// sparse stage-wise formulation (states and forces as variables, the
// dynamics as equality rows), whose normal equations are banded: O(N) per
// iteration, so 20 m (1400 periods) takes well under a second.
// Every answer is checked: the plan's forces are re-simulated on the same
// model and each bound and the terminal rest verified (within 1e-6 of
// the limit, relative); a plan that fails the check counts as not feasible,
// so min_time_s is always backed by a verified plan.
// Velocity mode (CraneParams::drive): the input is the drive's speed
// setpoint; the LP's variable is w_k = u_k - v_k, boxed by tau accel_limit
// (the acceleration limit at the start of each period, where the lag makes
// the acceleration largest), instead of the force. The jerk limit is not in
// the LP (a lower bound on the time).
// Offline only (crane-limit, tests, docs): allocates.
#pragma once

#include <vector>

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

struct MoveLimitOptions {
  /// Longest horizon tried, periods (2e4 = 1000 s at T = 0.05).
  int max_periods = 20000;
};

struct MoveLimit {
  bool ok = false;             ///< a verified plan was found
  int periods = 0;             ///< N*: the fewest periods that reach D and rest there
  double min_time_s = 0.0;     ///< N* T
  double max_violation = 0.0;  ///< largest bound or rest-row violation of the plan (SI units)
  int lp_solves = 0;           ///< LPs solved by the search
  std::vector<double>
      forces_n;  ///< the plan: one input per period (N* entries; velocity mode: setpoints, m/s)
};

/// The largest and smallest distance reachable in `periods` periods from
/// `initial` (its x ignored) ending at rest, by LP. ok = false when no plan
/// that ends at rest exists (or the LP did not converge).
struct ReachInterval {
  bool ok = false;
  double min_m = 0.0;
  double max_m = 0.0;
};
ReachInterval reachable_distances(const CraneParams& crane, const State& initial, int periods);

/// The minimum time to move by `distance_m` (signed, from the trolley's
/// position in `initial`) and be at rest there.
MoveLimit compute_move_limit(const CraneParams& crane, const State& initial, double distance_m,
                             const MoveLimitOptions& options = {});

}  // namespace craned
