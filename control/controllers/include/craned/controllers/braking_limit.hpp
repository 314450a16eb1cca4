// The physical limit of braking (paper-notes.md): the shortest payload reach
// max_k (x_k + l theta_k) - x_0 over piecewise-constant inputs (one per period
// T) on the linearised ZOH model, subject to |theta_k| <= theta_max at every
// sample, no reversing (v_k >= 0 in the braking direction), rest (v = theta
// = theta_dot = 0) at the end of the horizon, and the drive's limit:
//   force mode:    |F| <= F_max;
//   velocity mode: the input is the speed setpoint u_k of the drive's speed
//                  loop, the lag included in the model, with |u_k - v_k| /
//                  tau <= accel_limit (the acceleration is largest at the
//                  start of each period; planning_model() of linear_model.hpp);
//                  the jerk limit is not in the LP (it can only lengthen
//                  the stop, so the LP stays a lower bound);
// and, by SpeedBound, no cap on v (the paper's LP), v_k <= max(v_max, |v0|)
// (BrakingMpc's default), or v_k <= |v0| (speed_bound initial: the stop a
// drive's SS1 / SBR monitoring accepts). A linear program, solved here by
// bisection on the reach R, each step a feasibility QP (smallest inputs
// subject to reach <= R) with the QP solver.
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

#include <cstdint>
#include <memory>
#include <vector>

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

namespace qp {
class QpSolver;
}

struct BrakingLimitOptions {
  enum class SpeedBound : std::uint8_t { kNone, kVmax, kInitial };
  /// Periods until rest is required; 0: default_limit_horizon_steps(crane) (120 =
  /// 6 s for the paper's crane, longer for a longer swing period). Longer
  /// horizons can only lower the limit; 120 is within 0.1 % of 200 from
  /// every tested state of the paper's crane.
  int horizon_steps = 0;
  double tolerance_m = 1.0e-6;  ///< bisection tolerance on the reach
  /// The cap on v in every question of a BrakingLimitProblem (relative to
  /// each question's |v0|).
  SpeedBound speed_bound = SpeedBound::kNone;
};

/// max(120, 1.5 x (one swing period + v_max / a_stop) / T): the default
/// horizon of the limit, periods.
int default_limit_horizon_steps(const CraneParams& crane);

struct BrakingLimit {
  bool ok = false;    ///< a verified plan was found
  int qp_status = 0;  ///< craned::qp::QpStatus of the last failure
  /// Bisection steps whose QP failed other than by infeasibility (0 normally);
  /// the result is still a verified upper bound on the limit.
  int unproven_steps = 0;
  double payload_reach_m = 0.0;  ///< max_k (x_k + l theta_k) - x_0, braking direction
  double stop_time_s = 0.0;      ///< first sample from which |v| stays <= 1 mm/s
  double max_speed_mps = 0.0;    ///< the plan's largest |v| at the samples
  int horizon_steps = 0;         ///< the horizon used
  /// The verified plan: one input per period in the braking direction's
  /// frame (a force, or in velocity mode the drive's speed setpoint).
  std::vector<double> plan;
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
  /// Builds and factorises the QP on the crane's planning model (horizon N =
  /// options.horizon_steps or the default, N inputs: forces, or in velocity
  /// mode the setpoint's lead over v; 3N + 1 rows). `warm_start`: each solve starts from the
  /// previous one's active set (faster for many neighbouring states; the bisection of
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
