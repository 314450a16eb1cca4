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

/// The limit with rest required after exactly N periods.
BrakingLimit limit_for_horizon(const CraneParams& crane, const State& initial, int N,
                               const BrakingLimitOptions& options) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double tolerance_m = options.tolerance_m;
  const double l = crane.rope_length_m;
  // The planning model: forces, or in velocity mode the setpoint's lead
  // w = u - v with |w| <= tau a_max (the acceleration limit of every period).
  const Prediction pr = predict(planning_model(crane), N, N);
  const double dir = initial[kV] < 0.0 ? -1.0 : 1.0;
  State s = dir * initial;
  s[kX] = 0.0;
  const Eigen::VectorXd Y0 = pr.P * s;
  using SB = BrakingLimitOptions::SpeedBound;
  const double v0 = std::abs(initial[kV]);
  const double speed_cap = options.speed_bound == SB::kInitial ? v0
                           : options.speed_bound == SB::kVmax  ? std::max(crane.v_max_mps, v0)
                                                               : kInf;

  // Feasibility of "payload reach <= R" is a QP with the smallest forces as
  // objective (well conditioned, H = 2 I); the limit is the smallest feasible
  // R, found by bisection. (Minimising R directly needs a tiny regularisation
  // of the forces, which conditions the QP badly; bisection keeps every QP
  // well conditioned and every accepted answer checkable.)
  // (N-1) theta + (N-1) v + N payload + 3 terminal
  const int n = N, m = 3 * N + 1;
  const Eigen::MatrixXd H = 2.0 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(m, -kInf), hi = Eigen::VectorXd::Constant(m, kInf);
  // Rows: theta_k (k < N) both sides; v_k >= 0 (k < N); payload_k <= R
  // (k = 1..N); terminal v, theta, theta_dot = 0.
  int row = 0;
  for (int k = 1; k < N; ++k, ++row) {
    A.row(row) = pr.Psi.row(Prediction::row(k, kTheta));
    lo[row] = -crane.theta_max_rad - Y0[Prediction::row(k, kTheta)];
    hi[row] = crane.theta_max_rad - Y0[Prediction::row(k, kTheta)];
  }
  for (int k = 1; k < N; ++k, ++row) {
    A.row(row) = pr.Psi.row(Prediction::row(k, kV));
    lo[row] = -Y0[Prediction::row(k, kV)];
    hi[row] = speed_cap - Y0[Prediction::row(k, kV)];
  }
  const int payload_row = row;
  for (int k = 1; k <= N; ++k, ++row) {
    A.row(row) = pr.Psi.row(Prediction::row(k, kX)) + l * pr.Psi.row(Prediction::row(k, kTheta));
  }
  for (int c : {kV, kTheta, kThetaDot}) {
    A.row(row) = pr.Psi.row(Prediction::row(N, c));
    lo[row] = hi[row] = -Y0[Prediction::row(N, c)];
    ++row;
  }
  if (row != m) throw std::logic_error("compute_braking_limit: row count mismatch");
  const double input_limit = planning_input_limit(crane);
  const Eigen::VectorXd xl = Eigen::VectorXd::Constant(n, -input_limit);
  const Eigen::VectorXd xu = Eigen::VectorXd::Constant(n, input_limit);

  qp::QpSettings settings;
  settings.max_iterations = 20000;
  settings.warm_start = true;
  qp::QpSolver solver(n, m, settings);
  BrakingLimit out;
  qp::QpStatus st = solver.setup(H, A);
  out.qp_status = static_cast<int>(st);
  if (st != qp::QpStatus::kSolved) return out;
  // feasible(R): a plan of reach <= R was found AND verified. Every R that
  // passes is certified achievable, so the bisection result is always an
  // upper bound on the limit; a solve that fails for another reason than
  // infeasibility (iteration cap, round-off) only counts as "not shown".
  Eigen::VectorXd plan = Eigen::VectorXd::Zero(n);
  int unproven = 0;
  const auto feasible = [&](double reach_m) {
    for (int k = 1; k <= N; ++k) {
      hi[payload_row + k - 1] =
          reach_m - (Y0[Prediction::row(k, kX)] + l * Y0[Prediction::row(k, kTheta)]);
    }
    st = solver.solve(g, xl, xu, lo, hi);
    if (st != qp::QpStatus::kSolved) {
      if (st != qp::QpStatus::kInfeasible) ++unproven;
      return false;
    }
    const Eigen::VectorXd ax = A * solver.x();
    for (int i = 0; i < m; ++i) {
      if (ax[i] > hi[i] + 1e-7 || ax[i] < lo[i] - 1e-7) {
        ++unproven;
        return false;
      }
    }
    plan = solver.x();
    return true;
  };
  double bad = -1.0, good = 1.0;
  while (!feasible(good)) {
    if (good > 100.0) {
      out.qp_status = static_cast<int>(st);
      return out;
    }
    bad = good;
    good *= 2.0;
  }
  while (good - bad > tolerance_m) {
    const double mid = 0.5 * (good + bad);
    (feasible(mid) ? good : bad) = mid;
  }
  out.ok = true;
  out.qp_status = 0;
  out.unproven_steps = unproven;
  const Eigen::VectorXd Y = Y0 + pr.Psi * plan;
  // The reach includes the start (the payload may already be ahead).
  double reach = l * s[kTheta];
  int moving_until = 0;
  out.max_speed_mps = std::abs(s[kV]);
  for (int k = 1; k <= N; ++k) {
    reach = std::max(reach, Y[Prediction::row(k, kX)] + l * Y[Prediction::row(k, kTheta)]);
    if (std::abs(Y[Prediction::row(k, kV)]) > 1e-3) moving_until = k;
    out.max_speed_mps = std::max(out.max_speed_mps, std::abs(Y[Prediction::row(k, kV)]));
  }
  out.payload_reach_m = reach;
  out.stop_time_s = moving_until * crane.period_s;
  out.horizon_steps = N;
  out.plan.resize(static_cast<std::size_t>(N));
  for (int k = 0; k < N; ++k) {
    // Velocity mode: the setpoint u_k = v_k + w_k (v_k at the period's start).
    const double v_k = k == 0 ? s[kV] : Y[Prediction::row(k, kV)];
    out.plan[static_cast<std::size_t>(k)] = drive_command(crane, make_state(0, v_k, 0, 0), plan[k]);
  }
  return out;
}

}  // namespace

int default_limit_horizon_steps(const CraneParams& crane) {
  const double swing_period_s = 2.0 * std::numbers::pi / crane.swing_frequency_radps();
  const double stop_s = crane.v_max_mps / crane.stopping_deceleration_mps2();
  return std::max(120,
                  static_cast<int>(std::ceil(1.5 * (swing_period_s + stop_s) / crane.period_s)));
}

BrakingLimit compute_braking_limit(const CraneParams& crane, const State& initial,
                                   const BrakingLimitOptions& options) {
  const int N =
      options.horizon_steps > 0 ? options.horizon_steps : default_limit_horizon_steps(crane);
  return limit_for_horizon(crane, initial, std::max(2, N), options);
}

}  // namespace craned
