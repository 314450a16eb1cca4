// The physical limit of braking (paper-notes.md): the shortest payload reach
// max_k (x_k + l theta_k) - x_0 over piecewise-constant forces (one per period
// T) on the linearised ZOH model, subject to |F| <= F_max, |theta_k| <=
// theta_max at every sample, no reversing (v_k >= 0 in the braking direction)
// and rest (v = theta = theta_dot = 0) at the end of the horizon. A linear
// program, solved here by bisection on the reach R, each step a feasibility
// QP (smallest forces subject to reach <= R) with the QP solver.
// Offline only (crane-limit, tests, docs): allocates, takes milliseconds.
#pragma once

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

struct BrakingLimitOptions {
  /// Periods until rest is required (6 s at T = 0.05). Longer horizons can
  /// only lower the limit; 120 is within 0.1 % of 200 from every tested state.
  int horizon_steps = 120;
  double tolerance_m = 1.0e-6;  ///< bisection tolerance on the reach
};

struct BrakingLimit {
  bool ok = false;    ///< a verified plan was found
  int qp_status = 0;  ///< craned::qp::QpStatus of the last failure
  /// Bisection steps whose QP failed other than by infeasibility (0 normally);
  /// the result is still a verified upper bound on the limit.
  int unproven_steps = 0;
  double payload_reach_m = 0.0;  ///< max_k (x_k + l theta_k) - x_0, braking direction
  double stop_time_s = 0.0;      ///< first sample from which |v| stays <= 1 mm/s
};

/// The limit from `initial` (braking direction: sign of v, +x when v = 0).
BrakingLimit compute_braking_limit(const CraneParams& crane, const State& initial,
                                   const BrakingLimitOptions& options = {});

}  // namespace craned
