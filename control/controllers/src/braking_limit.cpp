#include "craned/controllers/braking_limit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "craned/model/linear_model.hpp"
#include "craned/qp/qp_solver.hpp"

namespace craned {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

const char* to_string(Feasibility f) {
  switch (f) {
    case Feasibility::kFeasible:
      return "feasible";
    case Feasibility::kInfeasible:
      return "infeasible";
    case Feasibility::kUnknown:
      return "unknown";
  }
  return "?";
}

// Feasibility of "payload reach <= R" is a QP with the smallest inputs as
// objective (well conditioned, H = 2 I); the limit is the smallest feasible
// R, found by bisection. (Minimising R directly needs a tiny regularisation
// of the forces, which conditions the QP badly; bisection keeps every QP
// well conditioned and every accepted answer checkable.)
// Rows: theta_k (k < N) both sides; -reversal <= v_k <= the speed cap (k <
// N); payload_k <= R (k = 1..N); terminal v, theta, theta_dot = 0 (or free).
// The input is the planning model's (linear_model.hpp): a force, or in
// velocity mode the setpoint's lead w = u - v with |w| <= tau a_max (the
// acceleration limit of every period).
struct BrakingLimitProblem::Impl {
  Prediction pr;
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, lo, hi, xl, xu, Y0, plan;
  State s;  ///< the braking-frame state of the current question
  int payload_row = 0;
  int unproven = 0;
  qp::QpStatus status = qp::QpStatus::kSolved;
  std::unique_ptr<qp::QpSolver> solver;
};

BrakingLimitProblem::BrakingLimitProblem(const CraneParams& crane,
                                         const BrakingLimitOptions& options, bool warm_start)
    : crane_(crane),
      options_(options),
      horizon_(std::max(2, options.horizon_steps > 0 ? options.horizon_steps
                                                     : default_limit_horizon_steps(crane))),
      impl_(std::make_unique<Impl>()) {
  Impl& p = *impl_;
  const int N = horizon_;
  const double l = crane.rope_length_m;
  p.pr = predict(planning_model(crane), N, N);
  const int n = N, m = 3 * N + 1;
  p.H = 2.0 * Eigen::MatrixXd::Identity(n, n);
  p.g = Eigen::VectorXd::Zero(n);
  p.A = Eigen::MatrixXd::Zero(m, n);
  p.lo = Eigen::VectorXd::Constant(m, -kInf);
  p.hi = Eigen::VectorXd::Constant(m, kInf);
  int row = 0;
  for (int k = 1; k < N; ++k, ++row) p.A.row(row) = p.pr.Psi.row(Prediction::row(k, kTheta));
  for (int k = 1; k < N; ++k, ++row) p.A.row(row) = p.pr.Psi.row(Prediction::row(k, kV));
  p.payload_row = row;
  for (int k = 1; k <= N; ++k, ++row) {
    p.A.row(row) =
        p.pr.Psi.row(Prediction::row(k, kX)) + l * p.pr.Psi.row(Prediction::row(k, kTheta));
  }
  for (int c : {kV, kTheta, kThetaDot}) p.A.row(row++) = p.pr.Psi.row(Prediction::row(N, c));
  if (row != m) throw std::logic_error("BrakingLimitProblem: row count mismatch");
  const double input_limit = planning_input_limit(crane);
  p.xl = Eigen::VectorXd::Constant(n, -input_limit);
  p.xu = Eigen::VectorXd::Constant(n, input_limit);
  p.plan = Eigen::VectorXd::Zero(n);
  qp::QpSettings settings;
  settings.max_iterations = 20000;
  settings.warm_start = warm_start;
  p.solver = std::make_unique<qp::QpSolver>(n, m, settings);
  p.status = p.solver->setup(p.H, p.A);
}

BrakingLimitProblem::~BrakingLimitProblem() = default;

void BrakingLimitProblem::load_state(const State& initial, const LimitConstraints& limits) {
  Impl& p = *impl_;
  const int N = horizon_;
  const double dir = initial[kV] < 0.0 ? -1.0 : 1.0;
  p.s = dir * initial;
  p.s[kX] = 0.0;
  p.Y0 = p.pr.P * p.s;
  const double theta_max =
      limits.theta_bound_rad > 0.0 ? limits.theta_bound_rad : crane_.theta_max_rad;
  using SB = BrakingLimitOptions::SpeedBound;
  const double v0 = std::abs(initial[kV]);
  const double speed_cap = options_.speed_bound == SB::kInitial ? v0
                           : options_.speed_bound == SB::kVmax  ? std::max(crane_.v_max_mps, v0)
                                                                : kInf;
  int row = 0;
  for (int k = 1; k < N; ++k, ++row) {
    p.lo[row] = -theta_max - p.Y0[Prediction::row(k, kTheta)];
    p.hi[row] = theta_max - p.Y0[Prediction::row(k, kTheta)];
  }
  for (int k = 1; k < N; ++k, ++row) {
    p.lo[row] = -std::max(0.0, limits.reversal_mps) - p.Y0[Prediction::row(k, kV)];
    p.hi[row] = speed_cap - p.Y0[Prediction::row(k, kV)];
  }
  row += N;  // payload rows: set per reach
  for (int c : {kV, kTheta, kThetaDot}) {
    if (limits.require_rest) {
      p.lo[row] = p.hi[row] = -p.Y0[Prediction::row(N, c)];
    } else {
      p.lo[row] = -kInf;
      p.hi[row] = kInf;
    }
    ++row;
  }
  p.unproven = 0;
}

// A plan of reach <= R found AND verified: every R that passes is certified
// achievable. A solve that fails for another reason than infeasibility
// (iteration cap, round-off) only counts as "not shown".
Feasibility BrakingLimitProblem::try_reach(double reach_m) {
  Impl& p = *impl_;
  const int N = horizon_;
  const double l = crane_.rope_length_m;
  for (int k = 1; k <= N; ++k) {
    p.hi[p.payload_row + k - 1] =
        reach_m - (p.Y0[Prediction::row(k, kX)] + l * p.Y0[Prediction::row(k, kTheta)]);
  }
  p.status = p.solver->solve(p.g, p.xl, p.xu, p.lo, p.hi);
  if (p.status != qp::QpStatus::kSolved) {
    if (p.status != qp::QpStatus::kInfeasible) {
      ++p.unproven;
      return Feasibility::kUnknown;
    }
    return Feasibility::kInfeasible;
  }
  const Eigen::VectorXd ax = p.A * p.solver->x();
  for (Eigen::Index i = 0; i < ax.size(); ++i) {
    if (ax[i] > p.hi[i] + 1e-7 || ax[i] < p.lo[i] - 1e-7) {
      ++p.unproven;
      return Feasibility::kUnknown;
    }
  }
  p.plan = p.solver->x();
  return Feasibility::kFeasible;
}

Feasibility BrakingLimitProblem::reach_feasible(const State& initial, double reach_m,
                                                const LimitConstraints& limits) {
  if (impl_->status == qp::QpStatus::kNotConvex || impl_->status == qp::QpStatus::kInvalidInput) {
    return Feasibility::kUnknown;
  }
  if (!initial.allFinite() || !std::isfinite(reach_m)) return Feasibility::kUnknown;
  load_state(initial, limits);
  return try_reach(reach_m);
}

BrakingLimit BrakingLimitProblem::limit(const State& initial, const LimitConstraints& limits) {
  Impl& p = *impl_;
  BrakingLimit out;
  if (p.status == qp::QpStatus::kNotConvex || p.status == qp::QpStatus::kInvalidInput) {
    out.qp_status = static_cast<int>(p.status);
    return out;
  }
  load_state(initial, limits);
  double bad = -1.0, good = 1.0;
  while (try_reach(good) != Feasibility::kFeasible) {
    if (good > 100.0) {
      out.qp_status = static_cast<int>(p.status);
      return out;
    }
    bad = good;
    good *= 2.0;
  }
  while (good - bad > options_.tolerance_m) {
    const double mid = 0.5 * (good + bad);
    (try_reach(mid) == Feasibility::kFeasible ? good : bad) = mid;
  }
  out.ok = true;
  out.qp_status = 0;
  out.unproven_steps = p.unproven;
  const int N = horizon_;
  const double l = crane_.rope_length_m;
  const Eigen::VectorXd Y = p.Y0 + p.pr.Psi * p.plan;
  // The reach includes the start (the payload may already be ahead).
  double reach = l * p.s[kTheta];
  int moving_until = 0;
  out.max_speed_mps = std::abs(p.s[kV]);
  for (int k = 1; k <= N; ++k) {
    reach = std::max(reach, Y[Prediction::row(k, kX)] + l * Y[Prediction::row(k, kTheta)]);
    if (std::abs(Y[Prediction::row(k, kV)]) > 1e-3) moving_until = k;
    out.max_speed_mps = std::max(out.max_speed_mps, std::abs(Y[Prediction::row(k, kV)]));
  }
  out.payload_reach_m = reach;
  out.stop_time_s = moving_until * crane_.period_s;
  out.horizon_steps = N;
  out.plan.resize(static_cast<std::size_t>(N));
  for (int k = 0; k < N; ++k) {
    // Velocity mode: the setpoint u_k = v_k + w_k (v_k at the period's start).
    const double v_k = k == 0 ? p.s[kV] : Y[Prediction::row(k, kV)];
    out.plan[static_cast<std::size_t>(k)] =
        drive_command(crane_, make_state(0, v_k, 0, 0), p.plan[k]);
  }
  return out;
}

int default_limit_horizon_steps(const CraneParams& crane) {
  const double swing_period_s = 2.0 * std::numbers::pi / crane.swing_frequency_radps();
  const double stop_s = crane.v_max_mps / crane.stopping_deceleration_mps2();
  return std::max(120,
                  static_cast<int>(std::ceil(1.5 * (swing_period_s + stop_s) / crane.period_s)));
}

BrakingLimit compute_braking_limit(const CraneParams& crane, const State& initial,
                                   const BrakingLimitOptions& options) {
  BrakingLimitProblem problem(crane, options, false);
  return problem.limit(initial);
}

}  // namespace craned
