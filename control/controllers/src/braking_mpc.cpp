#include "craned/controllers/braking_mpc.hpp"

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
/// The slack and the reach variable also get a quadratic weight, for strict
/// convexity and for scale: with q = w / (2 kFreeScale) their unconstrained
/// minimum lies at -kFreeScale instead of at -w / 2 (millions), which keeps
/// the active-set iteration away from round-off. The linear term still
/// dominates near the solution (s = 0, r ~ 0.01 .. 1 m), so the penalty
/// stays exact and the reach stays the leading objective.
constexpr double kFreeScale = 1.0;
/// Time constant of the velocity hold once at rest, s.
constexpr double kHoldTime_s = 0.5;
}  // namespace

// Variables: z = [u_0 .. u_{nu-1}, s (swing slack, rad), r (payload reach, m)].
// Rows, k = 1 .. N:
//   [0, N-1)        theta_k - s <= bound            (k < N)
//   [N-1, 2N-2)     theta_k + s >= -bound           (k < N)
//   [2N-2, 3N-3)    0 <= v_k <= speed cap           (k < N; cap: start())
//   [3N-3, 4N-3)    x_k + l theta_k - r <= 0        (k = 1 .. N)
//   last 3          v_N = theta_N = theta_dot_N = 0
BrakingMpc::BrakingMpc(const CraneParams& crane, const BrakingMpcConfig& config)
    : crane_(crane), config_(config), speed_cap_(crane.v_max_mps) {
  const Prediction pr = predict_blocked(discrete_model(crane_), config_.block_lengths);
  horizon_ = pr.horizon();
  moves_ = pr.moves();
  const int N = horizon_, nu = moves_, n = nu + 2;
  if (N < 2) throw std::invalid_argument("BrakingMpc: the horizon must be at least 2 periods");
  const int is = nu, ir = nu + 1;  // slack and reach columns
  const double l = crane_.rope_length_m;

  // Free responses of the rows, per state: row k-1 of each.
  Pv_.resize(N, 4);
  Ptheta_.resize(N, 4);
  Pthetadot_.resize(N, 4);
  Ppayload_.resize(N, 4);
  Eigen::MatrixXd Psi_v(N, nu), Psi_theta(N, nu), Psi_thetadot(N, nu), Psi_payload(N, nu);
  for (int k = 1; k <= N; ++k) {
    Pv_.row(k - 1) = pr.P.row(Prediction::row(k, kV));
    Ptheta_.row(k - 1) = pr.P.row(Prediction::row(k, kTheta));
    Pthetadot_.row(k - 1) = pr.P.row(Prediction::row(k, kThetaDot));
    Ppayload_.row(k - 1) =
        pr.P.row(Prediction::row(k, kX)) + l * pr.P.row(Prediction::row(k, kTheta));
    Psi_v.row(k - 1) = pr.Psi.row(Prediction::row(k, kV));
    Psi_theta.row(k - 1) = pr.Psi.row(Prediction::row(k, kTheta));
    Psi_thetadot.row(k - 1) = pr.Psi.row(Prediction::row(k, kThetaDot));
    Psi_payload.row(k - 1) =
        pr.Psi.row(Prediction::row(k, kX)) + l * pr.Psi.row(Prediction::row(k, kTheta));
  }

  // Energy of the predicted states, E_k = 1/2 s_k' W s_k (J): among the plans
  // of shortest reach, prefer the one that comes to rest first.
  const double M = crane_.trolley_mass_kg, mp = crane_.payload_mass_kg, grav = crane_.gravity_mps2;
  Matrix4 W = Matrix4::Zero();
  W(kV, kV) = M + mp;
  W(kV, kThetaDot) = W(kThetaDot, kV) = mp * l;
  W(kThetaDot, kThetaDot) = mp * l * l;
  W(kTheta, kTheta) = mp * grav * l;
  W *= config_.energy_weight_per_j;
  Eigen::MatrixXd WPsi(4 * N, nu);
  for (int k = 0; k < N; ++k) WPsi.middleRows(4 * k, 4) = W * pr.Psi.middleRows(4 * k, 4);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  H.topLeftCorner(nu, nu) = pr.Psi.transpose() * WPsi;
  energy_gradient_ = WPsi.transpose() * pr.P;  // gradient of sum E_k is Psi' W (P s0 + Psi U)
  for (int j = 0; j < nu; ++j) {
    H(j, j) += 2.0 * config_.input_weight_per_n2 * pr.block_lengths[static_cast<std::size_t>(j)];
  }
  H(is, is) = config_.swing_penalty_per_rad / kFreeScale;
  H(ir, ir) = config_.reach_weight_per_m / kFreeScale;
  g_.setZero(n);
  g_[is] = config_.swing_penalty_per_rad;
  g_[ir] = config_.reach_weight_per_m;

  const int m = 4 * N;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  a_lower_ = Eigen::VectorXd::Constant(m, -kInf);
  a_upper_ = Eigen::VectorXd::Constant(m, kInf);
  for (int k = 1; k < N; ++k) {
    A.block(k - 1, 0, 1, nu) = Psi_theta.row(k - 1);
    A(k - 1, is) = -1.0;
    A.block(N - 1 + k - 1, 0, 1, nu) = Psi_theta.row(k - 1);
    A(N - 1 + k - 1, is) = 1.0;
    A.block(2 * (N - 1) + k - 1, 0, 1, nu) = Psi_v.row(k - 1);
  }
  for (int k = 1; k <= N; ++k) {
    A.block(3 * (N - 1) + k - 1, 0, 1, nu) = Psi_payload.row(k - 1);
    A(3 * (N - 1) + k - 1, ir) = -1.0;
  }
  A.block(m - 3, 0, 1, nu) = Psi_v.row(N - 1);
  A.block(m - 2, 0, 1, nu) = Psi_theta.row(N - 1);
  A.block(m - 1, 0, 1, nu) = Psi_thetadot.row(N - 1);

  lower_ = Eigen::VectorXd::Constant(n, -crane_.force_max_n);
  upper_ = Eigen::VectorXd::Constant(n, crane_.force_max_n);
  lower_[is] = 0.0;
  upper_[is] = kInf;
  lower_[ir] = -kInf;
  upper_[ir] = kInf;
  pv_.setZero(N);
  ptheta_.setZero(N);
  pthetadot_.setZero(N);
  ppayload_.setZero(N);
  previous_.setZero(n);
  solver_ = std::make_unique<qp::QpSolver>(n, m);
  if (solver_->setup(H, A) != qp::QpStatus::kSolved) {
    throw std::invalid_argument("BrakingMpc: QP setup failed (check input_weight_per_n2 > 0)");
  }
  prime();
}

void BrakingMpc::prime() {
  // Leave the solver warm with the active set of a typical braking (half of
  // v_max, no swing), so that the first step after a braking decision starts
  // near its solution: about half the iterations of a start from the empty
  // set, and fewer than from the near-rest set a finished braking leaves.
  if (solve_from(make_state(0.0, 0.5 * crane_.v_max_mps, 0.0, 0.0)) != qp::QpStatus::kSolved) {
    solver_->clear_warm_start();
  }
}

qp::QpStatus BrakingMpc::solve_from(const State& s) {
  const int N = horizon_, nu = moves_;
  g_.head(nu).noalias() = energy_gradient_ * s;
  pv_.noalias() = Pv_ * s;
  ptheta_.noalias() = Ptheta_ * s;
  pthetadot_.noalias() = Pthetadot_ * s;
  ppayload_.noalias() = Ppayload_ * s;
  const double bound = crane_.theta_max_rad - config_.swing_margin_rad;
  for (int k = 1; k < N; ++k) {
    a_upper_[k - 1] = bound - ptheta_[k - 1];
    a_lower_[N - 1 + k - 1] = -bound - ptheta_[k - 1];
    a_lower_[2 * (N - 1) + k - 1] = -pv_[k - 1];
    a_upper_[2 * (N - 1) + k - 1] = speed_cap_ - pv_[k - 1];
  }
  for (int k = 1; k <= N; ++k) a_upper_[3 * (N - 1) + k - 1] = -ppayload_[k - 1];
  const int m = 4 * N;
  a_lower_[m - 3] = a_upper_[m - 3] = -pv_[N - 1];
  a_lower_[m - 2] = a_upper_[m - 2] = -ptheta_[N - 1];
  a_lower_[m - 1] = a_upper_[m - 1] = -pthetadot_[N - 1];
  return solver_->solve(g_, lower_, upper_, a_lower_, a_upper_);
}

BrakingMpc::~BrakingMpc() = default;

int BrakingMpc::qp_variables() const {
  return solver_->num_variables();
}
int BrakingMpc::qp_constraints() const {
  return solver_->num_constraints();
}

void BrakingMpc::start(const State& state, double /*t_s*/) {
  // Braking direction: the way the trolley moves; at standstill, the way the
  // momentum (the payload) moves.
  const double mass = crane_.trolley_mass_kg + crane_.payload_mass_kg;
  const double momentum =
      mass * state[kV] + crane_.payload_mass_kg * crane_.rope_length_m * state[kThetaDot];
  if (std::abs(state[kV]) > 1e-6) {
    direction_ = state[kV] > 0.0 ? 1.0 : -1.0;
  } else {
    direction_ = momentum >= 0.0 ? 1.0 : -1.0;
  }
  // No speeding up beyond the crane's limit: v_k <= max(v_max, |v0|), v0 the
  // speed at the braking decision. Without this row the reach LP may brake
  // hard and then accelerate the trolley again under a payload that swung
  // ahead, above v_max (0.322 m/s from v0 = v_max, theta_dot0 = 0.037 rad/s).
  // The cap is fixed for the whole braking, not re-taken from each step's
  // speed: a plan made at the decision stays feasible at the next steps
  // (a cap that shrinks with the measured speed above v_max forbids the
  // speed the previous plan counted on, and the swing bound is lost).
  speed_cap_ = std::max(crane_.v_max_mps, std::abs(state[kV]));
  at_rest_ = false;
  slack_ = 0.0;
  previous_.setZero();
  info_ = {};
}

double BrakingMpc::step(const State& state, double /*t_s*/) {
  info_ = {};
  const double amplitude = crane_.swing_amplitude_rad(state[kTheta], state[kThetaDot]);
  const double speed = std::abs(state[kV]);
  if (at_rest_ &&
      (speed > 3.0 * config_.rest_velocity_mps || amplitude > 3.0 * config_.rest_swing_rad)) {
    at_rest_ = false;  // pushed out of rest: brake again
  } else if (!at_rest_ && speed < config_.rest_velocity_mps && amplitude < config_.rest_swing_rad) {
    at_rest_ = true;
    prime();  // this step has no other QP to solve: get ready for the next braking
  }
  if (at_rest_) {
    // Hold: damp the centre-of-mass velocity (momentum / total mass) to 0.
    const double mass = crane_.trolley_mass_kg + crane_.payload_mass_kg;
    const double momentum = mass * state[kV] + crane_.payload_mass_kg * crane_.rope_length_m *
                                                   state[kThetaDot] * std::cos(state[kTheta]);
    info_.at_rest = true;
    return std::clamp(-momentum / kHoldTime_s, -crane_.force_max_n, crane_.force_max_n);
  }

  State s = direction_ * state;  // the braking frame: moving towards +x
  s[kX] = 0.0;                   // reach is measured from here
  const int nu = moves_;
  const qp::QpStatus st = solve_from(s);
  info_.qp_status = static_cast<int>(st);
  info_.qp_iterations = solver_->iterations();
  double force = 0.0;
  if (st == qp::QpStatus::kSolved) {
    previous_ = solver_->x();
    force = previous_[0];
    slack_ = previous_[nu];
  } else {
    // Not solved: the second move of the last solved plan (what it planned
    // for this period). previous_ is not shifted, so while the QP keeps
    // failing this same move is applied every period: a stale move, not the
    // rest of that plan. ok = false reports it (the loop carries it into the
    // record as controller_ok).
    info_.ok = false;
    force = previous_[std::min(1, nu - 1)];
    solver_->clear_warm_start();
  }
  return std::clamp(direction_ * force, -crane_.force_max_n, crane_.force_max_n);
}

}  // namespace craned
