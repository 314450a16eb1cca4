#include "craned/controllers/positioning_mpc.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "craned/model/linear_model.hpp"
#include "craned/qp/qp_solver.hpp"

namespace craned {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
/// The slacks' quadratic weight is w / (2 kFreeScale): strictly convex, and
/// their unconstrained minimum at -kFreeScale rather than at -w / 2, which
/// keeps the active-set iteration well scaled (see braking_mpc.cpp).
constexpr double kFreeScale = 1.0;
}  // namespace

PositioningMpc::PositioningMpc(const CraneParams& crane, const PositioningMpcConfig& config)
    : crane_(crane), config_(config), kind_(command_kind_for(crane)) {
  const int Np = config_.horizon_steps, Nc = config_.control_moves;
  if (Nc < 1 || Np < Nc) throw std::invalid_argument("PositioningMpc: need 1 <= Nc <= Np");
  horizon_ = Np;
  moves_ = Nc;
  const Prediction pr = predict(planning_model(crane_), Np, Nc);
  P_ = pr.P;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(4 * Np);
  Ptheta_.resize(Np, 4);
  Pv_.resize(Np, 4);
  Eigen::MatrixXd Psi_theta(Np, Nc), Psi_v(Np, Nc);
  soften_.resize(Np);
  for (int k = 1; k <= Np; ++k) {
    w[Prediction::row(k, kX)] = config_.weight_position_per_m2;
    w[Prediction::row(k, kV)] = config_.weight_velocity;
    w[Prediction::row(k, kTheta)] = config_.weight_theta;
    w[Prediction::row(k, kThetaDot)] = config_.weight_theta_dot;
    Ptheta_.row(k - 1) = pr.P.row(Prediction::row(k, kTheta));
    Pv_.row(k - 1) = pr.P.row(Prediction::row(k, kV));
    Psi_theta.row(k - 1) = pr.Psi.row(Prediction::row(k, kTheta));
    Psi_v.row(k - 1) = pr.Psi.row(Prediction::row(k, kV));
    const double kt = k * crane_.period_s;
    soften_[k - 1] = config_.c0 * std::exp(-config_.beta_per_s2 * kt * kt);
  }
  const int n = Nc + 2;  // moves, swing slack, velocity slack
  const Eigen::MatrixXd QPsi = w.asDiagonal() * pr.Psi;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  H.topLeftCorner(Nc, Nc) = 2.0 * (pr.Psi.transpose() * QPsi);
  const double e = planning_input_force_scale(crane_);  // N per unit of input
  for (int j = 0; j < Nc; ++j) {
    H(j, j) +=
        2.0 * config_.input_weight_per_n2 * e * e * pr.block_lengths[static_cast<std::size_t>(j)];
  }
  H(Nc, Nc) = config_.swing_penalty_per_rad / kFreeScale;
  H(Nc + 1, Nc + 1) = config_.velocity_penalty_per_mps / kFreeScale;
  G_ = -2.0 * QPsi.transpose();
  g_.setZero(n);
  g_[Nc] = config_.swing_penalty_per_rad;
  g_[Nc + 1] = config_.velocity_penalty_per_mps;

  // Rows: theta upper, theta lower, v upper, v lower (Np each).
  const int m = 4 * Np;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  for (int k = 0; k < Np; ++k) {
    A.block(k, 0, 1, Nc) = Psi_theta.row(k);
    A(k, Nc) = -1.0;
    A.block(Np + k, 0, 1, Nc) = Psi_theta.row(k);
    A(Np + k, Nc) = 1.0;
    A.block(2 * Np + k, 0, 1, Nc) = Psi_v.row(k);
    A(2 * Np + k, Nc + 1) = -1.0;
    A.block(3 * Np + k, 0, 1, Nc) = Psi_v.row(k);
    A(3 * Np + k, Nc + 1) = 1.0;
  }
  a_lower_ = Eigen::VectorXd::Constant(m, -kInf);
  a_upper_ = Eigen::VectorXd::Constant(m, kInf);
  lower_ = Eigen::VectorXd::Constant(n, -planning_input_limit(crane_));
  upper_ = Eigen::VectorXd::Constant(n, planning_input_limit(crane_));
  lower_[Nc] = lower_[Nc + 1] = 0.0;
  upper_[Nc] = upper_[Nc + 1] = kInf;
  residual_.setZero(4 * Np);
  ptheta_.setZero(Np);
  pv_.setZero(Np);
  solver_ = std::make_unique<qp::QpSolver>(n, m);
  if (solver_->setup(H, A) != qp::QpStatus::kSolved) {
    throw std::invalid_argument("PositioningMpc: QP setup failed (check the weights)");
  }
}

PositioningMpc::~PositioningMpc() = default;

int PositioningMpc::qp_variables() const {
  return solver_->num_variables();
}
int PositioningMpc::qp_constraints() const {
  return solver_->num_constraints();
}

void PositioningMpc::start(const State& /*state*/, double /*t_s*/) {
  solver_->clear_warm_start();
  info_ = {};
}

double PositioningMpc::step(const State& s, double /*t_s*/) {
  const int Np = horizon_, Nc = moves_;
  const double T = crane_.period_s;
  // R - P s0 with the softened reference (22)/(23) on position and its
  // difference quotient on velocity; theta and theta_dot towards 0.
  // The reference is rate-limited to v_max: far from the target the softened
  // step (1 - c)(x_target - r) would ask for many times v_max (12 m/s at the
  // first step towards 20 m), and the tracking cost, which then grows with
  // the distance to the target, outweighs the exact penalties of the speed
  // and swing rows. Limited, the reference never asks for more than the
  // crane may do, so the cost (and the multipliers the penalties must
  // exceed) stays bounded whatever the target.
  const double max_step = crane_.v_max_mps * T;
  residual_.noalias() = -P_ * s;
  double r_prev = s[kX];
  for (int k = 1; k <= Np; ++k) {
    const double c = soften_[k - 1];
    const double r = r_prev + std::clamp((1.0 - c) * (target_m_ - r_prev), -max_step, max_step);
    residual_[Prediction::row(k, kX)] += r;
    residual_[Prediction::row(k, kV)] += (r - r_prev) / T;
    r_prev = r;
  }
  g_.head(Nc).noalias() = G_ * residual_;
  ptheta_.noalias() = Ptheta_ * s;
  pv_.noalias() = Pv_ * s;
  const double bound = crane_.theta_max_rad - config_.swing_margin_rad;
  for (int k = 0; k < Np; ++k) {
    a_upper_[k] = bound - ptheta_[k];
    a_lower_[Np + k] = -bound - ptheta_[k];
    a_upper_[2 * Np + k] = crane_.v_max_mps - pv_[k];
    a_lower_[3 * Np + k] = -crane_.v_max_mps - pv_[k];
  }
  const qp::QpStatus st = solver_->solve(g_, lower_, upper_, a_lower_, a_upper_);
  info_ = {};
  info_.qp_status = static_cast<int>(st);
  info_.qp_iterations = solver_->iterations();
  double force = 0.0;
  if (st == qp::QpStatus::kSolved || st == qp::QpStatus::kMaxIterations) {
    force = solver_->x()[0];
    info_.ok = st == qp::QpStatus::kSolved;
  } else {
    info_.ok = false;  // force stays 0 N: the trolley coasts for this period
    solver_->clear_warm_start();
  }
  if (kind_ == CommandKind::kVelocity) {
    // The setpoint u = v + w (the fallback w = 0 holds the speed).
    force = std::clamp(drive_command(crane_, s, force), -crane_.v_max_mps, crane_.v_max_mps);
  } else {
    force = std::clamp(force, -crane_.force_max_n, crane_.force_max_n);
  }
  const double amplitude = crane_.swing_amplitude_rad(s[kTheta], s[kThetaDot]);
  info_.at_rest = std::abs(s[kX] - target_m_) < config_.arrive_tolerance_m &&
                  std::abs(s[kV]) < config_.rest_velocity_mps && amplitude < config_.rest_swing_rad;
  return force;
}

}  // namespace craned
