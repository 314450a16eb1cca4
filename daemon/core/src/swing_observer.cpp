#include "craned/daemon/swing_observer.hpp"

#include <algorithm>
#include <cmath>

#include "craned/model/linear_model.hpp"
#include "craned/model/state.hpp"

namespace craned::daemon {

namespace {
// The pendulum's linear model with the input the observer takes: the force
// (force mode: linearise()), or the trolley acceleration (velocity mode).
LinearModel pendulum_model(const CraneParams& crane) {
  if (!crane.velocity_mode()) return linearise(crane);
  LinearModel c;
  c.A.setZero();
  c.A(kX, kV) = 1.0;
  c.A(kTheta, kThetaDot) = 1.0;
  c.A(kThetaDot, kTheta) = -crane.gravity_mps2 / crane.rope_length_m;
  c.B << 0.0, 1.0, 0.0, -1.0 / crane.rope_length_m;
  return c;
}
}  // namespace

SwingObserver::SwingObserver(const CraneParams& crane, const SwingObserverConfig& config)
    : continuous_(pendulum_model(crane)), drive_(crane.drive) {
  const LinearModel d = discretise_zoh(continuous_, crane.period_s);
  a_ = d.A.block<2, 2>(kTheta, kTheta);
  b_ = d.B.segment<2>(kTheta);

  // Process noise: an unknown angular acceleration held over each period.
  const double T = crane.period_s;
  Vector2 g;
  g << 0.5 * T * T, T;
  const double q = config.swing_accel_noise_radps2 * config.swing_accel_noise_radps2;
  const Matrix2 Q = g * g.transpose() * q;
  const double R = config.angle_noise_rad * config.angle_noise_rad;

  // Steady-state gain: iterate the Riccati recursion until it settles.
  Matrix2 P = Matrix2::Identity();
  for (int i = 0; i < 10000; ++i) {
    const Matrix2 predicted = a_ * P * a_.transpose() + Q;
    const double innovation_var = predicted(0, 0) + R;
    const Vector2 k = predicted.col(0) / innovation_var;
    Matrix2 updated = predicted - k * predicted.row(0);
    updated = 0.5 * (updated + updated.transpose());
    const bool settled = (updated - P).cwiseAbs().maxCoeff() < 1e-18 && i > 10;
    P = updated;
    gain_ = k;
    if (settled) break;
  }
}

void SwingObserver::reset(double theta_rad, double theta_dot_radps) {
  x_ << theta_rad, theta_dot_radps;
}

void SwingObserver::update(double force_n, bool fresh, double theta_measured_rad) {
  x_ = a_ * x_ + b_ * force_n;
  if (fresh) correct(theta_measured_rad);
}

bool SwingObserver::predict(double dt_s, double force_n) {
  if (dt_s == 0.0) return true;
  if (!(dt_s > 0.0 && dt_s <= 1.0)) return false;
  const LinearModel d = zoh_step(continuous_, dt_s);
  x_ = d.A.block<2, 2>(kTheta, kTheta) * x_ + d.B.segment<2>(kTheta) * force_n;
  return true;
}

double SwingObserver::input_for(double command, double v_mps, double dt_s) const {
  if (drive_.mode != DriveParams::Mode::kVelocity) return command;
  if (!(dt_s > 0.0)) return 0.0;
  const double a = (command - v_mps) * -std::expm1(-dt_s / drive_.speed_lag_s) / dt_s;
  return std::clamp(a, -drive_.accel_limit_mps2, drive_.accel_limit_mps2);
}

void SwingObserver::correct(double theta_measured_rad) {
  x_ += gain_ * (theta_measured_rad - x_(0));
}

}  // namespace craned::daemon
