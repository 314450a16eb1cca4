#include "reference_loop.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

namespace craned::bench {
namespace {

constexpr double kForceLimitN = 10.0;
constexpr double kSwingLimitRad = 0.02;
constexpr double kInputWeight = 0.01;

State initial_state() {
  return make_state(0.0, 0.3, 0.01, 0.0);
}

/// Qbar = blockdiag(diag(0, 100, 1000, 10)) over the horizon.
Eigen::VectorXd state_weights(int horizon) {
  Eigen::VectorXd q(kStateSize * horizon);
  for (int k = 1; k <= horizon; ++k) {
    q(Prediction::row(k, kX)) = 0.0;
    q(Prediction::row(k, kV)) = 100.0;
    q(Prediction::row(k, kTheta)) = 1000.0;
    q(Prediction::row(k, kThetaDot)) = 10.0;
  }
  return q;
}

}  // namespace

ReferenceLoop::ReferenceLoop()
    : model_(discrete_model(CraneParams{})),
      solver_(kHorizon, kHorizon),
      cold_solver_(kHorizon, kHorizon, qp::QpSettings{500, 1e-10, 1e-12, false}),
      x_free_(kHorizon),
      g_(kHorizon),
      u_lower_(Eigen::VectorXd::Constant(kHorizon, -kForceLimitN)),
      u_upper_(Eigen::VectorXd::Constant(kHorizon, kForceLimitN)),
      row_lower_(kHorizon),
      row_upper_(kHorizon),
      row_value_(kHorizon) {
  const Prediction pred = predict(model_, kHorizon, kHorizon);
  const Eigen::VectorXd q = state_weights(kHorizon);
  // J = (P s0 + Psi U)' Qbar (P s0 + Psi U) + 0.01 U'U = 1/2 U' H U + g' U + const.
  const Eigen::MatrixXd q_psi = q.asDiagonal() * pred.Psi;
  const Eigen::MatrixXd H = 2.0 * (pred.Psi.transpose() * q_psi +
                                   kInputWeight * Eigen::MatrixXd::Identity(kHorizon, kHorizon));
  gradient_of_state_ = 2.0 * q_psi.transpose() * pred.P;

  A_.resize(kHorizon, kHorizon);
  theta_of_state_.resize(kHorizon, kStateSize);
  row_scale_.resize(kHorizon);
  for (int k = 1; k <= kHorizon; ++k) {
    const int r = Prediction::row(k, kTheta);
    row_scale_(k - 1) = 1.0 / pred.Psi.row(r).norm();
    A_.row(k - 1) = row_scale_(k - 1) * pred.Psi.row(r);
    theta_of_state_.row(k - 1) = row_scale_(k - 1) * pred.P.row(r);
  }
  if (solver_.setup(H, A_) != qp::QpStatus::kSolved ||
      cold_solver_.setup(H, A_) != qp::QpStatus::kSolved) {
    throw std::runtime_error("reference problem: QP setup failed");
  }
  hessian_llt_.compute(H);
  if (hessian_llt_.info() != Eigen::Success) {
    throw std::runtime_error("reference problem: H is not positive definite");
  }
  start_episode();
}

void ReferenceLoop::start_episode() {
  state_ = initial_state();
}

void ReferenceLoop::load_state_dependent_terms() {
  g_.noalias() = gradient_of_state_ * state_;
  row_value_.noalias() = theta_of_state_ * state_;  // scaled theta_k with U = 0
  row_lower_ = -kSwingLimitRad * row_scale_ - row_value_;
  row_upper_ = kSwingLimitRad * row_scale_ - row_value_;
}

SolveSample ReferenceLoop::step(BaselineSample* baselines) {
  using Clock = std::chrono::steady_clock;
  const auto us = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::micro>(b - a).count();
  };
  load_state_dependent_terms();
  SolveSample sample;
  const auto start = Clock::now();
  sample.status = solver_.solve(g_, u_lower_, u_upper_, row_lower_, row_upper_);
  const auto stop = Clock::now();
  sample.solve_us = us(start, stop);
  sample.iterations = solver_.iterations();
  sample.violation = violation();
  if (baselines != nullptr) {
    const auto c0 = Clock::now();
    baselines->cold_status = cold_solver_.solve(g_, u_lower_, u_upper_, row_lower_, row_upper_);
    const auto c1 = Clock::now();
    baselines->cold_us = us(c0, c1);
    baselines->cold_iterations = cold_solver_.iterations();
    baselines->cold_difference = (cold_solver_.x() - solver_.x()).cwiseAbs().maxCoeff();
    const auto u0 = Clock::now();
    x_free_.noalias() = -g_;
    hessian_llt_.solveInPlace(x_free_);
    const auto u1 = Clock::now();
    baselines->unconstrained_us = us(u0, u1);
  }
  const double u0 = solver_.x()(0);
  state_ = model_.A * state_ + model_.B * u0;
  return sample;
}

double ReferenceLoop::violation() const {
  const Eigen::VectorXd& u = solver_.x();
  double worst = 0.0;
  for (int j = 0; j < kHorizon; ++j) {
    worst = std::max({worst, u(j) - u_upper_(j), u_lower_(j) - u(j)});
    const double row = A_.row(j).dot(u);
    worst = std::max({worst, row - row_upper_(j), row_lower_(j) - row});
  }
  return worst;
}

}  // namespace craned::bench
