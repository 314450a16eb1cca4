#include "craned/controllers/paper_braking_mpc.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "craned/model/linear_model.hpp"
#include "craned/qp/qp_solver.hpp"

namespace craned {

PaperBrakingMpc::PaperBrakingMpc(const CraneParams& crane, const PaperBrakingMpcConfig& config)
    : crane_(crane), config_(config), kind_(command_kind_for(crane)), speed_cap_(crane.v_max_mps) {
  const int Np = config_.horizon_steps, Nc = config_.control_moves;
  if (Nc < 1 || Np < Nc) throw std::invalid_argument("PaperBrakingMpc: need 1 <= Nc <= Np");
  // Single-period moves over the whole horizon; keeping the first Nc columns
  // makes the moves after Nc zero, as eq. (10) has it.
  const Prediction full = predict(planning_model(crane_), Np, Np);
  P_ = full.P;
  const Eigen::MatrixXd Psi = full.Psi.leftCols(Nc);
  weights_.setZero(4 * Np);
  for (int k = 1; k <= Np; ++k) {
    weights_[Prediction::row(k, kV)] = config_.weight_velocity;
    weights_[Prediction::row(k, kTheta)] = config_.weight_theta;
    weights_[Prediction::row(k, kThetaDot)] = config_.weight_theta_dot;
  }
  // J = (R - P s0 - Psi U)' Q (...) + r U'U = 1/2 U' H U + g' U + const.
  const Eigen::MatrixXd QPsi = weights_.asDiagonal() * Psi;
  const double e = planning_input_force_scale(crane_);  // N per unit of input
  const Eigen::MatrixXd H = 2.0 * (Psi.transpose() * QPsi + config_.input_weight_per_n2 * e * e *
                                                                Eigen::MatrixXd::Identity(Nc, Nc));
  G_ = -2.0 * QPsi.transpose();
  residual_.setZero(4 * Np);
  g_.setZero(Nc);
  const double inf = std::numeric_limits<double>::infinity();
  lower_ = Eigen::VectorXd::Constant(Nc, -inf);
  upper_ = Eigen::VectorXd::Constant(Nc, inf);
  a_lower_.resize(0);
  a_upper_.resize(0);
  solver_ = std::make_unique<qp::QpSolver>(Nc, 0);
  const Eigen::MatrixXd A(0, Nc);
  if (solver_->setup(H, A) != qp::QpStatus::kSolved) {
    throw std::invalid_argument("PaperBrakingMpc: the QP Hessian is not positive definite");
  }
}

PaperBrakingMpc::~PaperBrakingMpc() = default;

int PaperBrakingMpc::qp_variables() const {
  return solver_->num_variables();
}
int PaperBrakingMpc::qp_constraints() const {
  return solver_->num_constraints();
}

void PaperBrakingMpc::start(const State& state, double t_s) {
  y0_ = state;
  t0_s_ = t_s;
  speed_cap_ = std::max(crane_.v_max_mps, std::abs(state[kV]));
  solver_->clear_warm_start();
  info_ = {};
}

double PaperBrakingMpc::step(const State& s, double t_s) {
  const double T = crane_.period_s;
  const int Np = config_.horizon_steps;
  const double k0 = std::round((t_s - t0_s_) / T);
  // R - P s0, reference (12) aligned with the predicted steps.
  residual_.noalias() = -P_ * s;
  for (int k = 1; k <= Np; ++k) {
    const double shape = 1.0 - std::tanh(config_.lambda_per_s * (k0 + k) * T);
    for (int c = kV; c <= kThetaDot; ++c) residual_[Prediction::row(k, c)] += shape * y0_[c];
  }
  g_.noalias() = G_ * residual_;
  // (17) and (18) on the first move; a_max clamped at 0 once the swing
  // amplitude exceeds theta_max (the paper leaves that case open).
  const double M = crane_.trolley_mass_kg, m = crane_.payload_mass_kg;
  const double l = crane_.rope_length_m, g = crane_.gravity_mps2;
  const double amplitude = crane_.swing_amplitude_rad(s[kTheta], s[kThetaDot]);
  const double a_max = std::max(0.0, std::sqrt(l * g) / T * (crane_.theta_max_rad - amplitude));
  if (kind_ == CommandKind::kVelocity) {
    // (18) on the trolley acceleration w_0 / tau; the drive's limit on every move.
    const double w_max = planning_input_limit(crane_);
    for (int j = 0; j < config_.control_moves; ++j) {
      const double limit = j == 0 ? std::min(w_max, crane_.drive.speed_lag_s * a_max) : w_max;
      lower_[j] = -limit;
      upper_[j] = limit;
    }
    const qp::QpStatus st = solver_->solve(g_, lower_, upper_, a_lower_, a_upper_);
    info_ = {};
    info_.qp_status = static_cast<int>(st);
    info_.qp_iterations = solver_->iterations();
    double w = 0.0;  // the fallback holds the speed
    if (st == qp::QpStatus::kSolved || st == qp::QpStatus::kMaxIterations) {
      w = solver_->x()[0];
      info_.ok = st == qp::QpStatus::kSolved;
    } else {
      info_.ok = false;
    }
    info_.at_rest =
        std::abs(s[kV]) < config_.rest_velocity_mps && amplitude < config_.rest_swing_rad;
    return std::clamp(drive_command(crane_, s, w), -speed_cap_, speed_cap_);
  }
  const double gravity_n = m * g * s[kTheta];
  double lo = std::max(-crane_.force_max_n, -M * a_max - gravity_n);
  double hi = std::min(crane_.force_max_n, M * a_max - gravity_n);
  if (lo > hi) lo = hi = std::clamp(-gravity_n, -crane_.force_max_n, crane_.force_max_n);
  lower_[0] = lo;
  upper_[0] = hi;
  const qp::QpStatus st = solver_->solve(g_, lower_, upper_, a_lower_, a_upper_);
  info_ = {};
  info_.qp_status = static_cast<int>(st);
  info_.qp_iterations = solver_->iterations();
  double force = 0.0;
  if (st == qp::QpStatus::kSolved || st == qp::QpStatus::kMaxIterations) {
    force = solver_->x()[0];
    info_.ok = st == qp::QpStatus::kSolved;
  } else {
    info_.ok = false;
    force = std::clamp(-gravity_n, lo, hi);
  }
  force = std::clamp(force, -crane_.force_max_n, crane_.force_max_n);
  info_.at_rest = std::abs(s[kV]) < config_.rest_velocity_mps && amplitude < config_.rest_swing_rad;
  return force;
}

}  // namespace craned
