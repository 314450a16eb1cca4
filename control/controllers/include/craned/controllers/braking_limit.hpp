// The physical limit of braking (paper-notes.md): the shortest payload reach
// max_k (x_k + l theta_k) - x_0 over piecewise-constant forces (one per period
// T) on the linearised ZOH model, subject to |F| <= F_max, |theta_k| <=
// theta_max at every sample, no reversing (v_k >= 0 in the braking direction)
// and rest (v = theta = theta_dot = 0) at the end of the horizon. A linear
// program, solved here by bisection on the reach R, each step a feasibility
// QP (smallest forces subject to reach <= R) with the QP solver.
//
// BrakingLimitProblem builds the QP once for a crane and a horizon (the
// state and the limits enter only the QP's bounds) and answers many
// questions with it: the limit from a state (bisection), or the one
// question the learned model's physics check asks at start-up, "can any
// plan keep the reach <= R from this state?" (one solve; learned_model.hpp).
// Its constraints can be relaxed per question (a larger swing bound, some
// reversing, no rest at the end): a relaxed problem has a lower optimum, so
// "infeasible" for the relaxed problem proves that no trajectory that keeps
// those relaxed constraints reaches less than R.
//
// Offline and start-up only (crane-limit, crane-learn, model loading, tests):
// allocates at construction, a bisection takes milliseconds.
#pragma once

#include <memory>

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

namespace qp {
class QpSolver;
}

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

/// The constraints of one question (the LP of paper-notes.md by default).
struct LimitConstraints {
  /// |theta_k| <= this at every sample k = 1 .. N-1; <= 0: the crane's theta_max.
  double theta_bound_rad = 0.0;
  /// v_k >= -reversal_mps in the braking direction, k = 1 .. N-1 (0: no reversing).
  double reversal_mps = 0.0;
  /// v = theta = theta_dot = 0 after the horizon.
  bool require_rest = true;
};

enum class Feasibility { kFeasible, kInfeasible, kUnknown };
const char* to_string(Feasibility f);

class BrakingLimitProblem {
 public:
  /// Builds and factorises the QP (horizon N = options.horizon_steps, N
  /// forces, 3N + 1 rows). `warm_start`: each solve starts from the previous
  /// one's active set (faster for many neighbouring states; the bisection of
  /// compute_braking_limit runs cold).
  BrakingLimitProblem(const CraneParams& crane, const BrakingLimitOptions& options = {},
                      bool warm_start = false);
  ~BrakingLimitProblem();
  BrakingLimitProblem(const BrakingLimitProblem&) = delete;
  BrakingLimitProblem& operator=(const BrakingLimitProblem&) = delete;

  /// Whether a plan keeps the payload reach <= reach_m from `initial`
  /// (braking direction: sign of v, +x when v = 0) under `limits`.
  /// kFeasible: a plan was found and checked against every row; kInfeasible:
  /// the solver proved that none exists; kUnknown: the solver failed
  /// otherwise (iteration cap), or the plan failed the check.
  Feasibility reach_feasible(const State& initial, double reach_m,
                             const LimitConstraints& limits = {});

  /// The limit (smallest feasible reach) by bisection, as compute_braking_limit.
  BrakingLimit limit(const State& initial, const LimitConstraints& limits = {});

  int horizon_steps() const { return horizon_; }

 private:
  void load_state(const State& initial, const LimitConstraints& limits);
  Feasibility try_reach(double reach_m);

  CraneParams crane_;
  BrakingLimitOptions options_;
  int horizon_ = 0;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The limit from `initial` (braking direction: sign of v, +x when v = 0).
BrakingLimit compute_braking_limit(const CraneParams& crane, const State& initial,
                                   const BrakingLimitOptions& options = {});

}  // namespace craned
