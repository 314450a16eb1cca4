#include "craned/controllers/fast_positioning_mpc.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "craned/model/linear_model.hpp"
#include "craned/qp/qp_solver.hpp"

namespace craned {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
/// The slacks' quadratic weight is w / (2 kFreeScale): strictly convex, and
/// their unconstrained minimum at -kFreeScale (see braking_mpc.cpp).
constexpr double kFreeScale = 1.0;
/// A plan counts as meeting the hard swing and position rows when its
/// slacks are below these (rad, m): round-off of the active-set solution.
constexpr double kZeroSwingSlack_rad = 1e-7;
constexpr double kZeroPositionSlack_m = 1e-6;
}  // namespace

// Variables: z = [u_0 .. u_{nu-1}, s_theta (rad), s_x (m)].
// Rows, k = 1 .. N, then one group of four per block end j = 0 .. nu-1:
//   [0, N)          theta_k - s_theta <= bound
//   [N, 2N)         theta_k + s_theta >= -bound
//   [2N, 3N)        -cap <= v_k <= cap
//   [3N, 4N)        x_k - s_x <= U          (no overshoot, travel ahead)
//   [4N, 5N)        x_k + s_x >= L          (travel behind)
//   [5N, 6N)        x_k + l theta_k - s_x <= target   (the payload does not overshoot)
//   6N + 4j + c     c = 0: x, 1: v, 2: theta, 3: theta_dot at the end of block j
std::vector<int> FastPositioningMpc::block_lengths(const CraneParams& crane,
                                                   const FastPositioningConfig& config) {
  const double swing_period_s = 2.0 * std::numbers::pi / crane.swing_frequency_radps();
  const double horizon_s = config.horizon_swing_periods * swing_period_s +
                           crane.v_max_mps / crane.stopping_deceleration_mps2();
  const int N = std::max(2, static_cast<int>(std::ceil(horizon_s / crane.period_s - 1e-9)));
  return growing_blocks(N, config.fine_moves, config.control_moves);
}

FastPositioningMpc::FastPositioningMpc(const CraneParams& crane,
                                       const FastPositioningConfig& config)
    : crane_(crane), config_(config), kind_(command_kind_for(crane)), speed_cap_(crane.v_max_mps) {
  const std::vector<int> blocks = block_lengths(crane_, config_);
  const Prediction pr = predict_blocked(planning_model(crane_), blocks);
  horizon_ = pr.horizon();
  moves_ = pr.moves();
  const int N = horizon_, nu = moves_, n = nu + 2;
  const int is = nu, ix = nu + 1;
  ends_.resize(static_cast<std::size_t>(nu));
  int end = 0;
  for (int j = 0; j < nu; ++j)
    ends_[static_cast<std::size_t>(j)] = end += blocks[static_cast<std::size_t>(j)];

  Px_.resize(N, 4);
  Pv_.resize(N, 4);
  Ptheta_.resize(N, 4);
  Pthetadot_.resize(N, 4);
  const double l = crane_.rope_length_m;
  Eigen::MatrixXd Psi_x(N, nu), Psi_v(N, nu), Psi_theta(N, nu), Psi_thetadot(N, nu);
  for (int k = 1; k <= N; ++k) {
    Px_.row(k - 1) = pr.P.row(Prediction::row(k, kX));
    Pv_.row(k - 1) = pr.P.row(Prediction::row(k, kV));
    Ptheta_.row(k - 1) = pr.P.row(Prediction::row(k, kTheta));
    Pthetadot_.row(k - 1) = pr.P.row(Prediction::row(k, kThetaDot));
    Psi_x.row(k - 1) = pr.Psi.row(Prediction::row(k, kX));
    Psi_v.row(k - 1) = pr.Psi.row(Prediction::row(k, kV));
    Psi_theta.row(k - 1) = pr.Psi.row(Prediction::row(k, kTheta));
    Psi_thetadot.row(k - 1) = pr.Psi.row(Prediction::row(k, kThetaDot));
  }

  psi_x_end_ = Psi_x.row(N - 1).transpose();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  // (input / its limit)^2: (F / F_max)^2, or in velocity mode (w / (tau
  // accel_limit))^2 = (a / accel_limit)^2.
  const double input_limit = planning_input_limit(crane_);
  for (int j = 0; j < nu; ++j) {
    H(j, j) = 2.0 * config_.input_weight_per_fmax2 * blocks[static_cast<std::size_t>(j)] /
              (input_limit * input_limit);
  }
  H(is, is) = config_.swing_penalty_per_rad / kFreeScale;
  H(ix, ix) = config_.position_penalty_per_m / kFreeScale;
  // Progress: minimise the distance to go summed over the horizon, i.e.
  // maximise sum_k x_k. Its gradient does not depend on the state or on the
  // target (positions are measured from the trolley), so the multipliers the
  // exact penalties must exceed are the same for every distance.
  g_.setZero(n);
  g_.head(nu) = -config_.progress_weight_per_m * Psi_x.colwise().sum().transpose();
  g_[is] = config_.swing_penalty_per_rad;
  g_[ix] = config_.position_penalty_per_m;
  // Arriving: the arrival time is fixed by the terminal rows; among the
  // plans that meet it, the one with the least force (no progress term: it
  // would rush the trolley to the target with the payload still swinging).
  g_far_ = g_;
  g_arrive_ = g_;
  g_arrive_.head(nu).setZero();

  const int m = 6 * N + 4 * nu;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  for (int k = 0; k < N; ++k) {
    A.block(k, 0, 1, nu) = Psi_theta.row(k);
    A(k, is) = -1.0;
    A.block(N + k, 0, 1, nu) = Psi_theta.row(k);
    A(N + k, is) = 1.0;
    A.block(2 * N + k, 0, 1, nu) = Psi_v.row(k);
    A.block(3 * N + k, 0, 1, nu) = Psi_x.row(k);
    A(3 * N + k, ix) = -1.0;
    A.block(4 * N + k, 0, 1, nu) = Psi_x.row(k);
    A(4 * N + k, ix) = 1.0;
    A.block(5 * N + k, 0, 1, nu) = Psi_x.row(k) + l * Psi_theta.row(k);
    A(5 * N + k, ix) = -1.0;
  }
  for (int j = 0; j < nu; ++j) {
    const int k = ends_[static_cast<std::size_t>(j)] - 1;
    A.block(6 * N + 4 * j + 0, 0, 1, nu) = Psi_x.row(k);
    A.block(6 * N + 4 * j + 1, 0, 1, nu) = Psi_v.row(k);
    A.block(6 * N + 4 * j + 2, 0, 1, nu) = Psi_theta.row(k);
    A.block(6 * N + 4 * j + 3, 0, 1, nu) = Psi_thetadot.row(k);
  }
  a_lower_ = Eigen::VectorXd::Constant(m, -kInf);
  a_upper_ = Eigen::VectorXd::Constant(m, kInf);
  lower_ = Eigen::VectorXd::Constant(n, -input_limit);
  upper_ = Eigen::VectorXd::Constant(n, input_limit);
  lower_[is] = lower_[ix] = 0.0;
  upper_[is] = upper_[ix] = kInf;
  px_.setZero(N);
  pv_.setZero(N);
  ptheta_.setZero(N);
  pthetadot_.setZero(N);
  plan_.setZero(n);
  bound_sides_.setZero(n);
  row_sides_.setZero(m);
  solver_ = std::make_unique<qp::QpSolver>(n, m);
  if (solver_->setup(H, A) != qp::QpStatus::kSolved) {
    throw std::invalid_argument(
        "FastPositioningMpc: QP setup failed (check input_weight_per_fmax2 > 0)");
  }

  // The horizon must be able to stop the crane from v_max, with the swing
  // limit held, from every swing state of the operating envelope (amplitude
  // up to 0.75 theta_max): otherwise the far-mode plan, which always keeps a
  // stop within the horizon, would need the slack at cruise speed.
  const double edge = 0.75 * crane_.theta_max_rad;
  const double rate = edge / std::sqrt(crane_.rope_length_m / crane_.gravity_mps2);
  const double far = 1e6;
  const State checks[] = {
      make_state(0.0, crane_.v_max_mps, 0.0, 0.0), make_state(0.0, crane_.v_max_mps, edge, 0.0),
      make_state(0.0, crane_.v_max_mps, -edge, 0.0), make_state(0.0, crane_.v_max_mps, 0.0, rate),
      make_state(0.0, crane_.v_max_mps, 0.0, -rate)};
  for (const State& s : checks) {
    load_frame(s, far, -far, far);
    load_terminal(-1, far);
    const qp::QpStatus st = solver_->solve(g_, lower_, upper_, a_lower_, a_upper_);
    if (st != qp::QpStatus::kSolved || solver_->x()[is] > kZeroSwingSlack_rad) {
      throw std::invalid_argument(
          "FastPositioningMpc: the horizon of " + std::to_string(N) + " periods (" +
          std::to_string(N * crane_.period_s) +
          " s) cannot stop this crane from v_max within the swing limit from every state of the "
          "envelope; raise horizon_swing_periods");
    }
  }
  solver_->clear_warm_start();
  start(State::Zero(), 0.0);
}

FastPositioningMpc::~FastPositioningMpc() = default;

int FastPositioningMpc::qp_variables() const {
  return solver_->num_variables();
}
int FastPositioningMpc::qp_constraints() const {
  return solver_->num_constraints();
}

void FastPositioningMpc::set_target(double x_target_m) {
  if (x_target_m != target_m_) {
    mode_ = Mode::kFar;
    arrival_ = -1;
  }
  target_m_ = x_target_m;
}

void FastPositioningMpc::set_travel_limits(double x_min_m, double x_max_m) {
  if (!std::isfinite(x_min_m) || !std::isfinite(x_max_m) || !(x_min_m < x_max_m)) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "FastPositioningMpc: travel limits x_min_m = %g, x_max_m = %g: both must be "
                  "finite and x_min_m < x_max_m",
                  x_min_m, x_max_m);
    throw std::invalid_argument(buf);
  }
  x_min_m_ = x_min_m;
  x_max_m_ = x_max_m;
}

void FastPositioningMpc::start(const State& state, double /*t_s*/) {
  // The speed cap is taken at the GOTO (as BrakingMpc at its decision): a
  // start above v_max stays feasible and never speeds up.
  speed_cap_ = std::max(crane_.v_max_mps, std::abs(state[kV]));
  direction_ = target_m_ >= state[kX] ? 1.0 : -1.0;
  mode_ = Mode::kFar;
  arrival_ = -1;
  plan_.setZero();
  plan_age_ = 0;
  info_ = {};
}

void FastPositioningMpc::load_frame(const State& s, double distance_m, double lower_m,
                                    double upper_m) {
  const int N = horizon_;
  px_.noalias() = Px_ * s;
  pv_.noalias() = Pv_ * s;
  ptheta_.noalias() = Ptheta_ * s;
  pthetadot_.noalias() = Pthetadot_ * s;
  const double bound = crane_.theta_max_rad - config_.swing_margin_rad;
  const double upper = std::min(distance_m, upper_m);
  for (int k = 0; k < N; ++k) {
    a_upper_[k] = bound - ptheta_[k];
    a_lower_[N + k] = -bound - ptheta_[k];
    a_lower_[2 * N + k] = -speed_cap_ - pv_[k];
    a_upper_[2 * N + k] = speed_cap_ - pv_[k];
    a_upper_[3 * N + k] = upper - px_[k];
    a_lower_[4 * N + k] = lower_m - px_[k];
    a_upper_[5 * N + k] = distance_m - px_[k] - crane_.rope_length_m * ptheta_[k];
  }
}

void FastPositioningMpc::load_terminal(int arrival, double distance_m) {
  const int N = horizon_, nu = moves_;
  for (int j = 0; j < nu; ++j) {
    const int r = 6 * N + 4 * j;
    const int k = ends_[static_cast<std::size_t>(j)] - 1;
    const bool rest = arrival >= 0 ? j >= arrival : j == nu - 1;
    const bool at_target = arrival >= 0 && j >= arrival;
    a_lower_[r] = at_target ? distance_m - px_[k] : -kInf;
    a_upper_[r] = at_target ? distance_m - px_[k] : kInf;
    a_lower_[r + 1] = rest ? -pv_[k] : -kInf;
    a_upper_[r + 1] = rest ? -pv_[k] : kInf;
    a_lower_[r + 2] = rest ? -ptheta_[k] : -kInf;
    a_upper_[r + 2] = rest ? -ptheta_[k] : kInf;
    a_lower_[r + 3] = rest ? -pthetadot_[k] : -kInf;
    a_upper_[r + 3] = rest ? -pthetadot_[k] : kInf;
  }
}

bool FastPositioningMpc::try_solve(int arrival, double distance_m) {
  load_terminal(arrival, distance_m);
  if (have_warm_) solver_->set_warm_start(bound_sides_, row_sides_);
  const qp::QpStatus st = solver_->solve(g_far_, lower_, upper_, a_lower_, a_upper_);
  ++solves_;
  info_.qp_iterations += solver_->iterations();
  info_.qp_status = static_cast<int>(st);
  if (st != qp::QpStatus::kSolved) return false;
  const Eigen::VectorXd& x = solver_->x();
  // Arriving means meeting the swing and position rows exactly; the far
  // plan may lean on the slacks (exact penalty) when nothing better exists.
  if (arrival >= 0 && (x[moves_] > kZeroSwingSlack_rad || x[moves_ + 1] > kZeroPositionSlack_m)) {
    return false;
  }
  plan_ = x;
  plan_age_ = 0;
  have_warm_ = solver_->active_set(bound_sides_, row_sides_);
  return true;
}

bool FastPositioningMpc::far_plan_reaches(double distance_m) const {
  // The last (far) plan ends at the target: it stops there within the horizon.
  const double x_end = px_[horizon_ - 1] + psi_x_end_.dot(plan_.head(moves_));
  return x_end >= distance_m - kZeroPositionSlack_m;
}

double FastPositioningMpc::step(const State& state, double /*t_s*/) {
  info_ = {};
  solves_ = 0;
  const double to_go = target_m_ - state[kX];
  const double amplitude = crane_.swing_amplitude_rad(state[kTheta], state[kThetaDot]);
  const double speed = std::abs(state[kV]);
  if (mode_ == Mode::kHold &&
      (std::abs(to_go) > 3.0 * config_.arrive_tolerance_m ||
       speed > 3.0 * config_.rest_velocity_mps || amplitude > 3.0 * config_.rest_swing_rad)) {
    mode_ = Mode::kFar;  // pushed out of rest: move again
    arrival_ = -1;
  } else if (mode_ != Mode::kHold && std::abs(to_go) < config_.arrive_tolerance_m &&
             speed < config_.rest_velocity_mps && amplitude < config_.rest_swing_rad) {
    mode_ = Mode::kHold;
    arrival_ = -1;
  }
  const double mass = crane_.trolley_mass_kg + crane_.payload_mass_kg;
  const bool velocity = kind_ == CommandKind::kVelocity;
  if (mode_ == Mode::kHold && velocity) {
    // Hold: a position loop through the drive's speed loop (time constant
    // hold_time_s), within the speed a slow hold needs.
    info_.at_rest = true;
    const double v_hold =
        std::min(crane_.v_max_mps, 3.0 * config_.arrive_tolerance_m / config_.hold_time_s);
    return std::clamp(to_go / config_.hold_time_s, -v_hold, v_hold);
  }
  if (mode_ == Mode::kHold) {
    // Hold: a critically damped loop on the centre of mass (its velocity is
    // momentum / total mass), slow enough not to excite the swing.
    const double v_cm = (mass * state[kV] + crane_.payload_mass_kg * crane_.rope_length_m *
                                                state[kThetaDot] * std::cos(state[kTheta])) /
                        mass;
    const double tau = config_.hold_time_s;
    info_.at_rest = true;
    return std::clamp(mass * (to_go / (tau * tau) - 2.0 * v_cm / tau), -crane_.force_max_n,
                      crane_.force_max_n);
  }

  // The move frame: the target ahead (+x), positions from the trolley. The
  // direction is re-taken only while no arrival is planned, so that a few
  // millimetres of overshoot are corrected in the same frame.
  if (mode_ == Mode::kFar && std::abs(to_go) > config_.arrive_tolerance_m) {
    direction_ = to_go >= 0.0 ? 1.0 : -1.0;
  }
  const double d = direction_;
  State s = d * state;
  s[kX] = 0.0;
  const double distance = d * to_go;
  const double lower = d > 0.0 ? x_min_m_ - state[kX] : state[kX] - x_max_m_;
  const double upper = d > 0.0 ? x_max_m_ - state[kX] : state[kX] - x_min_m_;
  speed_cap_ = std::max(speed_cap_, speed);
  load_frame(s, distance, lower, upper);

  const int nu = moves_;
  bool ok = false;
  if (mode_ == Mode::kArrive) {
    // The arrival planned last period is one period closer now.
    const int expected = ends_[static_cast<std::size_t>(arrival_)] - 1;
    int j0 = 0;
    while (j0 < nu - 1 && ends_[static_cast<std::size_t>(j0)] < expected) ++j0;
    if (try_solve(j0, distance)) {
      ok = true;
      arrival_ = j0;
      if (j0 > 0 && try_solve(j0 - 1, distance)) arrival_ = j0 - 1;
    } else if (try_solve(nu - 1, distance)) {
      // Later than planned (model mismatch): the earliest arrival after j0.
      int bad = j0, good = nu - 1;
      while (good - bad > 1) {
        const int mid = (bad + good) / 2;
        (try_solve(mid, distance) ? good : bad) = mid;
      }
      // plan_ is the last success, i.e. `good`'s (good only moves on success).
      ok = true;
      arrival_ = good;
    } else {
      mode_ = Mode::kFar;
      arrival_ = -1;
    }
  }
  if (mode_ == Mode::kFar) {
    ok = try_solve(-1, distance);
    if (ok && far_plan_reaches(distance) && try_solve(nu - 1, distance)) {
      // The target is within the horizon: the earliest arrival, by bisection.
      int bad = -1, good = nu - 1;
      while (good - bad > 1) {
        const int mid = (bad + good) / 2;
        (try_solve(mid, distance) ? good : bad) = mid;
      }
      mode_ = Mode::kArrive;
      arrival_ = good;
    }
  }

  double force = 0.0;
  if (ok) {
    force = plan_[0];
  } else {
    // Keep following the last good plan (its move for the current period).
    info_.ok = false;
    ++plan_age_;
    int j = 0;
    while (j < nu - 1 && ends_[static_cast<std::size_t>(j)] <= plan_age_) ++j;
    force = plan_[j];
  }
  // Velocity mode: the setpoint u = v + w (in the move frame, mirrored back).
  const double limit = velocity ? speed_cap_ : crane_.force_max_n;
  return std::clamp(d * drive_command(crane_, s, force), -limit, limit);
}

}  // namespace craned
