#include "craned/controllers/braking_mpc.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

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
/// A derived horizon: this many times one swing period plus the stopping time.
constexpr double kDerivedHorizonFactor = 1.25;
/// Derived blocking: kDerivedSingleMoves single-period moves, then moves of
/// 1/kDerivedFinePerSwing of a swing period (at least one period) up to
/// kDerivedFineSwings swing periods, then kDerivedCoarseMoves growing blocks.
/// The shortest reach is decided within the first swing period (the
/// payload's first excursion and its removal), so that is where the plan
/// needs its resolution; the coarse tail only has to bring the crane to rest.
constexpr int kDerivedSingleMoves = 5;
constexpr double kDerivedFinePerSwing = 50.0;
constexpr double kDerivedFineSwings = 0.7;
constexpr int kDerivedCoarseMoves = 15;
/// A plan speed below this counts as stopped when the ramp is derived, m/s.
constexpr double kPlanStopped_mps = 1e-4;
/// The horizon check: the swing slack of a plan that keeps the bound, rad.
constexpr double kZeroSwingSlack_rad = 1e-7;

/// The scales of a crane's braking: the kinetic energy at v_max (J), the
/// stopping distance from v_max at the stopping deceleration (m), and the
/// drive's force (N; velocity mode: the force (M + m) accel_limit stands for).
struct BrakingScales {
  double energy_j, reach_m, force_n;
};
BrakingScales braking_scales(const CraneParams& c) {
  const double mass = c.trolley_mass_kg + c.payload_mass_kg;
  return {0.5 * mass * c.v_max_mps * c.v_max_mps,
          c.v_max_mps * c.v_max_mps / (2.0 * c.stopping_deceleration_mps2()),
          c.velocity_mode() ? mass * c.drive.accel_limit_mps2 : c.force_max_n};
}
}  // namespace

BrakingMpc::WeightScales BrakingMpc::weight_scales(const CraneParams& crane) {
  // The weights are those of the paper's crane (CraneParams{}); another
  // crane's energy and input terms keep their share of the cost against the
  // reach term: exactly 1 for the paper's crane.
  const BrakingScales c = braking_scales(crane), ref = braking_scales(CraneParams{});
  const double reach = c.reach_m / ref.reach_m;
  const double force = ref.force_n / c.force_n;
  return {ref.energy_j / c.energy_j * reach, force * force * reach};
}

int BrakingMpc::minimum_horizon_steps(const CraneParams& crane) {
  const double swing_period_s = 2.0 * std::numbers::pi / crane.swing_frequency_radps();
  return static_cast<int>(std::ceil(swing_period_s / crane.period_s - 1e-9));
}

std::vector<int> BrakingMpc::block_lengths(const CraneParams& crane,
                                           const BrakingMpcConfig& config) {
  if (!config.block_lengths.empty()) return config.block_lengths;
  const double swing_period_s = 2.0 * std::numbers::pi / crane.swing_frequency_radps();
  const double stop_s = crane.v_max_mps / crane.stopping_deceleration_mps2();
  const double T = crane.period_s;
  const int N =
      static_cast<int>(std::ceil(kDerivedHorizonFactor * (swing_period_s + stop_s) / T - 1e-9));
  const int fine_length =
      std::max(1, static_cast<int>(std::lround(swing_period_s / kDerivedFinePerSwing / T)));
  const int fine_until = static_cast<int>(std::lround(kDerivedFineSwings * swing_period_s / T));
  std::vector<int> blocks;
  int t = 0;
  for (; t < std::min(kDerivedSingleMoves, N); ++t) blocks.push_back(1);
  while (t < fine_until && t + fine_length <= N) {
    blocks.push_back(fine_length);
    t += fine_length;
  }
  if (t < N) {
    // The rest in growing blocks (growing_blocks() without its fine part).
    const std::vector<int> tail = growing_blocks(N - t + 1, 1, kDerivedCoarseMoves + 1);
    blocks.insert(blocks.end(), tail.begin() + 1, tail.end());
  }
  return blocks;
}

// Variables: z = [u_0 .. u_{nu-1}, s (swing slack, rad), r (payload reach, m),
//                 (speed_bound initial) s_v (speed slack, m/s)].
// Rows, k = 1 .. N:
//   [0, N-1)        theta_k - s <= bound            (k < N)
//   [N-1, 2N-2)     theta_k + s >= -bound           (k < N)
//   [2N-2, 3N-3)    0 <= v_k <= speed cap           (k < N; cap: start())
//   [3N-3, 4N-3)    x_k + l theta_k - r <= 0        (k = 1 .. N)
//   [4N-3, 4N)      v_N = theta_N = theta_dot_N = 0
//   speed_bound initial, ramp_row_ + k - 1:   v_k - s_v <= c_k       (k < N)
// The moves are the planning model's input (planning_model()): the force, or
// in velocity mode the setpoint's lead w = u - v, each within
// planning_input_limit().
BrakingMpc::BrakingMpc(const CraneParams& crane, const BrakingMpcConfig& config)
    : crane_(crane),
      config_(config),
      kind_(command_kind_for(crane)),
      speed_rows_(config.speed_bound == BrakingMpcConfig::SpeedBound::kInitial),
      speed_cap_(crane.v_max_mps),
      hold_speed_(crane.v_max_mps) {
  const std::vector<int> blocks = block_lengths(crane_, config_);
  const Prediction pr = predict_blocked(planning_model(crane_), blocks);
  horizon_ = pr.horizon();
  moves_ = pr.moves();
  const int N = horizon_, nu = moves_;
  if (N < 2) throw std::invalid_argument("BrakingMpc: the horizon must be at least 2 periods");
  is_ = nu;
  ir_ = nu + 1;
  iv_ = speed_rows_ ? nu + 2 : -1;
  const int n = nu + (speed_rows_ ? 3 : 2);
  const double l = crane_.rope_length_m;

  // Free responses of the rows, per state: row k-1 of each.
  Pv_.resize(N, 4);
  Ptheta_.resize(N, 4);
  Pthetadot_.resize(N, 4);
  Ppayload_.resize(N, 4);
  Psi_v_.resize(N, nu);
  Eigen::MatrixXd Psi_theta(N, nu), Psi_thetadot(N, nu), Psi_payload(N, nu);
  for (int k = 1; k <= N; ++k) {
    Pv_.row(k - 1) = pr.P.row(Prediction::row(k, kV));
    Ptheta_.row(k - 1) = pr.P.row(Prediction::row(k, kTheta));
    Pthetadot_.row(k - 1) = pr.P.row(Prediction::row(k, kThetaDot));
    Ppayload_.row(k - 1) =
        pr.P.row(Prediction::row(k, kX)) + l * pr.P.row(Prediction::row(k, kTheta));
    Psi_v_.row(k - 1) = pr.Psi.row(Prediction::row(k, kV));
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
  const WeightScales scales = weight_scales(crane_);
  W *= config_.energy_weight_per_j * scales.energy;
  Eigen::MatrixXd WPsi(4 * N, nu);
  for (int k = 0; k < N; ++k) WPsi.middleRows(4 * k, 4) = W * pr.Psi.middleRows(4 * k, 4);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  H.topLeftCorner(nu, nu) = pr.Psi.transpose() * WPsi;
  state_gradient_ = WPsi.transpose() * pr.P;  // gradient of sum E_k is Psi' W (P s0 + Psi U)
  // Regularisation r_u sum_j b_j e_j^2: e_j the force (force mode), or the
  // force (M + m) w_j / tau the move's initial acceleration stands for.
  const double e = planning_input_force_scale(crane_);
  for (int j = 0; j < nu; ++j) {
    H(j, j) += 2.0 * config_.input_weight_per_n2 * scales.input * e * e *
               pr.block_lengths[static_cast<std::size_t>(j)];
  }
  H(is_, is_) = config_.swing_penalty_per_rad / kFreeScale;
  H(ir_, ir_) = config_.reach_weight_per_m / kFreeScale;
  g_.setZero(n);
  g_[is_] = config_.swing_penalty_per_rad;
  g_[ir_] = config_.reach_weight_per_m;
  if (speed_rows_) {
    H(iv_, iv_) = config_.speed_penalty_per_mps / kFreeScale;
    g_[iv_] = config_.speed_penalty_per_mps;
  }

  ramp_row_ = 4 * N;
  const int m = ramp_row_ + (speed_rows_ ? N - 1 : 0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  a_lower_ = Eigen::VectorXd::Constant(m, -kInf);
  a_upper_ = Eigen::VectorXd::Constant(m, kInf);
  for (int k = 1; k < N; ++k) {
    A.block(k - 1, 0, 1, nu) = Psi_theta.row(k - 1);
    A(k - 1, is_) = -1.0;
    A.block(N - 1 + k - 1, 0, 1, nu) = Psi_theta.row(k - 1);
    A(N - 1 + k - 1, is_) = 1.0;
    A.block(2 * (N - 1) + k - 1, 0, 1, nu) = Psi_v_.row(k - 1);
    if (speed_rows_) {
      A.block(ramp_row_ + k - 1, 0, 1, nu) = Psi_v_.row(k - 1);
      A(ramp_row_ + k - 1, iv_) = -1.0;
    }
  }
  for (int k = 1; k <= N; ++k) {
    A.block(3 * (N - 1) + k - 1, 0, 1, nu) = Psi_payload.row(k - 1);
    A(3 * (N - 1) + k - 1, ir_) = -1.0;
  }
  A.block(4 * N - 3, 0, 1, nu) = Psi_v_.row(N - 1);
  A.block(4 * N - 2, 0, 1, nu) = Psi_theta.row(N - 1);
  A.block(4 * N - 1, 0, 1, nu) = Psi_thetadot.row(N - 1);

  // The drive's limit on every move: |F| <= F_max, or |w| <= tau accel_limit.
  const double input_limit = planning_input_limit(crane_);
  lower_ = Eigen::VectorXd::Constant(n, -input_limit);
  upper_ = Eigen::VectorXd::Constant(n, input_limit);
  lower_[is_] = 0.0;
  upper_[is_] = kInf;
  lower_[ir_] = -kInf;
  upper_[ir_] = kInf;
  if (speed_rows_) {
    lower_[iv_] = 0.0;
    upper_[iv_] = kInf;
  }
  pv_.setZero(N);
  ptheta_.setZero(N);
  pthetadot_.setZero(N);
  ppayload_.setZero(N);
  previous_.setZero(n);
  solver_ = std::make_unique<qp::QpSolver>(n, m);
  if (solver_->setup(H, A) != qp::QpStatus::kSolved) {
    throw std::invalid_argument("BrakingMpc: QP setup failed (check input_weight_per_n2 > 0)");
  }
  check_horizon();
  prime();
}

void BrakingMpc::check_horizon() {
  const int minimum = minimum_horizon_steps(crane_);
  const auto seconds = [this](int periods) { return std::to_string(periods * crane_.period_s); };
  if (horizon_ < minimum) {
    throw std::invalid_argument(
        "the horizon of " + std::to_string(horizon_) + " periods (" + seconds(horizon_) +
        " s) is shorter than one swing period of this crane (" + std::to_string(minimum) +
        " periods, " + seconds(minimum) +
        " s); lengthen it, or leave block_lengths out to derive it from the crane");
  }
  // From v_max at the edge of the envelope, in 8 swing phases, the plan
  // must stop within the horizon with the swing bound held (no slack).
  const double edge = 0.75 * crane_.theta_max_rad;
  const double sqrt_l_over_g = std::sqrt(crane_.rope_length_m / crane_.gravity_mps2);
  for (int i = 0; i < 8; ++i) {
    const double phi = i * std::numbers::pi / 4.0;
    const State s = make_state(0.0, crane_.v_max_mps, edge * std::cos(phi),
                               edge * std::sin(phi) / sqrt_l_over_g);
    start(s, 0.0);
    const qp::QpStatus st = solve_from(s, 0.0);
    if (st != qp::QpStatus::kSolved || solver_->x()[is_] > kZeroSwingSlack_rad) {
      throw std::invalid_argument(
          "the horizon of " + std::to_string(horizon_) + " periods (" + seconds(horizon_) +
          " s) cannot stop this crane from v_max within the swing limit from every state of the "
          "envelope; lengthen it, or leave block_lengths out to derive it from the crane");
    }
  }
  solver_->clear_warm_start();
  start(State::Zero(), 0.0);
}

void BrakingMpc::prime() {
  // Leave the solver warm with the active set of a typical braking (half of
  // v_max, no swing), so that the first step after a braking decision starts
  // near its solution: about half the iterations of a start from the empty
  // set, and fewer than from the near-rest set a finished braking leaves.
  // The caps of a braking from v_max, without a ramp; the braking's own
  // caps are restored afterwards (they hold if it is pushed out of rest).
  const bool ramp_active = ramp_active_;
  const double hold = hold_speed_, cap = speed_cap_;
  ramp_active_ = false;
  hold_speed_ = speed_cap_ = crane_.v_max_mps;
  if (solve_from(make_state(0.0, 0.5 * crane_.v_max_mps, 0.0, 0.0), 0.0) != qp::QpStatus::kSolved) {
    solver_->clear_warm_start();
  }
  ramp_active_ = ramp_active;
  hold_speed_ = hold;
  speed_cap_ = cap;
}

qp::QpStatus BrakingMpc::solve_from(const State& s, double elapsed_s) {
  const int N = horizon_, nu = moves_;
  g_.head(nu).noalias() = state_gradient_ * s;
  pv_.noalias() = Pv_ * s;
  ptheta_.noalias() = Ptheta_ * s;
  pthetadot_.noalias() = Pthetadot_ * s;
  ppayload_.noalias() = Ppayload_ * s;
  const double bound = crane_.theta_max_rad - config_.swing_margin_rad;
  const double T = crane_.period_s;
  for (int k = 1; k < N; ++k) {
    a_upper_[k - 1] = bound - ptheta_[k - 1];
    a_lower_[N - 1 + k - 1] = -bound - ptheta_[k - 1];
    a_lower_[2 * (N - 1) + k - 1] = -pv_[k - 1];
    a_upper_[2 * (N - 1) + k - 1] = speed_cap_ - pv_[k - 1];
    if (speed_rows_) {
      // The controller's side of the ramp: hold_speed_ until t1, then linear
      // to 0 at t_stop (before the decision's plan: hold_speed_ throughout).
      double cap = hold_speed_;
      if (ramp_active_) {
        const double t = elapsed_s + k * T;
        if (t >= line_stop_s_) {
          cap = 0.0;
        } else if (t > line_t1_s_) {
          cap = hold_speed_ * (line_stop_s_ - t) / (line_stop_s_ - line_t1_s_);
        }
      }
      a_upper_[ramp_row_ + k - 1] = cap - pv_[k - 1];
    }
  }
  for (int k = 1; k <= N; ++k) a_upper_[3 * (N - 1) + k - 1] = -ppayload_[k - 1];
  a_lower_[4 * N - 3] = a_upper_[4 * N - 3] = -pv_[N - 1];
  a_lower_[4 * N - 2] = a_upper_[4 * N - 2] = -ptheta_[N - 1];
  a_lower_[4 * N - 1] = a_upper_[4 * N - 1] = -pthetadot_[N - 1];
  return solver_->solve(g_, lower_, upper_, a_lower_, a_upper_);
}

void BrakingMpc::derive_ramp(const State& s) {
  const int N = horizon_, nu = moves_;
  const double T = crane_.period_s;
  const Eigen::VectorXd& x = solver_->x();
  const auto planned = [&](int k) {
    return k == 0 ? s[kV] : pv_[k - 1] + Psi_v_.row(k - 1).dot(x.head(nu));
  };
  // The plan's largest speed (|v0| unless the swing needed more).
  double top = std::max(hold_speed_, s[kV]);
  for (int k = 1; k < N; ++k) top = std::max(top, planned(k));
  // The ramp falls at the crane's stopping deceleration a_stop (what the
  // swing limit allows for good; a safe brake ramp is set as a
  // deceleration), from the latest t1 that keeps every planned speed below
  // it, plus ramp_time_margin_s for the plans of the later steps.
  const double a_stop = crane_.stopping_deceleration_mps2();
  double t1 = 0.0;
  for (int k = 0; k < N; ++k) {
    const double v = planned(k);
    if (v > kPlanStopped_mps) t1 = std::max(t1, k * T - (top - v) / a_stop);
  }
  t1 += config_.ramp_time_margin_s;
  const double stop = t1 + top / a_stop;
  hold_speed_ = top;
  line_t1_s_ = t1;
  line_stop_s_ = stop;
  ramp_active_ = true;
  ramp_.valid = true;
  ramp_.hold_speed_mps = top + config_.ramp_speed_tolerance_mps;
  ramp_.hold_s = t1;
  ramp_.stop_s = stop;
  ramp_.standstill_mps = config_.ramp_speed_tolerance_mps;
}

BrakingMpc::~BrakingMpc() = default;

int BrakingMpc::qp_variables() const {
  return solver_->num_variables();
}
int BrakingMpc::qp_constraints() const {
  return solver_->num_constraints();
}

void BrakingMpc::start(const State& state, double t_s) {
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
  t0_s_ = t_s;
  at_rest_ = false;
  slack_ = 0.0;
  speed_slack_ = 0.0;
  previous_.setZero();
  info_ = {};
  ramp_ = {};
  ramp_active_ = false;
  hold_speed_ = speed_cap_;
  if (speed_rows_) {
    // speed_bound initial: plan the braking with |v| <= |v0| now, and fix
    // the monitored ramp from that plan.
    hold_speed_ = std::abs(state[kV]);
    State s = direction_ * state;
    s[kX] = 0.0;
    if (solve_from(s, 0.0) == qp::QpStatus::kSolved) {
      derive_ramp(s);
    } else {
      // No plan: the ramp stays the hold speed (plus the tolerance) over the
      // whole horizon, which the controller keeps (it never speeds up).
      solver_->clear_warm_start();
      ramp_.valid = true;
      ramp_.hold_speed_mps = hold_speed_ + config_.ramp_speed_tolerance_mps;
      ramp_.hold_s = ramp_.stop_s = horizon_ * crane_.period_s + config_.ramp_time_margin_s;
      ramp_.standstill_mps = config_.ramp_speed_tolerance_mps;
    }
  }
}

double BrakingMpc::step(const State& state, double t_s) {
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
  const bool velocity = kind_ == CommandKind::kVelocity;
  if (at_rest_) {
    info_.at_rest = true;
    if (velocity) return 0.0;  // the drive's speed loop holds the trolley
    // Hold: damp the centre-of-mass velocity (momentum / total mass) to 0.
    const double mass = crane_.trolley_mass_kg + crane_.payload_mass_kg;
    const double momentum = mass * state[kV] + crane_.payload_mass_kg * crane_.rope_length_m *
                                                   state[kThetaDot] * std::cos(state[kTheta]);
    return std::clamp(-momentum / kHoldTime_s, -crane_.force_max_n, crane_.force_max_n);
  }

  State s = direction_ * state;  // the braking frame: moving towards +x
  s[kX] = 0.0;                   // reach is measured from here
  const int nu = moves_;
  const qp::QpStatus st = solve_from(s, t_s - t0_s_);
  info_.qp_status = static_cast<int>(st);
  info_.qp_iterations = solver_->iterations();
  double command = 0.0;
  if (st == qp::QpStatus::kSolved) {
    previous_ = solver_->x();
    command = previous_[0];
    slack_ = previous_[is_];
    speed_slack_ = speed_rows_ ? previous_[iv_] : 0.0;
  } else {
    // Not solved: the second move of the last solved plan (what it planned
    // for this period). previous_ is not shifted, so while the QP keeps
    // failing this same move is applied every period: a stale move, not the
    // rest of that plan. ok = false reports it (the loop carries it into the
    // record as controller_ok).
    info_.ok = false;
    command = previous_[std::min(1, nu - 1)];
    solver_->clear_warm_start();
  }
  // Velocity mode: the setpoint u = v + w (in the braking frame, mirrored back).
  const double limit = velocity ? speed_cap_ : crane_.force_max_n;
  return std::clamp(direction_ * drive_command(crane_, s, command), -limit, limit);
}

}  // namespace craned
