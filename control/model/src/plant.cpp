#include "craned/model/plant.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace craned {

double NonlinearPlant::trolley_acceleration(const State& s, double force_n) const {
  return trolley_acceleration(s, force_n, fixed_rope());
}

double NonlinearPlant::trolley_acceleration(const State& s, double force_n,
                                            const RopeMotion& rope) const {
  const double M = p_.trolley_mass_kg, m = p_.payload_mass_kg, l = rope.length_m,
               g = p_.gravity_mps2;
  const double st = std::sin(s[kTheta]), ct = std::cos(s[kTheta]);
  const double td = s[kThetaDot];
  // Eq. (3) with the hoist: the rope's acceleration l'' pulls the trolley
  // back by m l'' sin(theta); the Coriolis terms 2 m l' theta' cos(theta) of
  // the two Lagrange equations cancel (docs/control.md).
  return (m * g * st * ct + m * l * td * td * st - m * rope.accel_mps2 * st + force_n) /
         (M + m * st * st);
}

State NonlinearPlant::derivative(const State& s, double force_n) const {
  return derivative(s, force_n, fixed_rope());
}

State NonlinearPlant::derivative(const State& s, double force_n, const RopeMotion& rope) const {
  const double l = rope.length_m, g = p_.gravity_mps2;
  const double a = trolley_acceleration(s, force_n, rope);
  // l theta'' + 2 l' theta' + x'' cos(theta) + g sin(theta) = 0.
  const double theta_dd =
      (-std::cos(s[kTheta]) * a - g * std::sin(s[kTheta]) - 2.0 * rope.speed_mps * s[kThetaDot]) /
      l;
  State d;
  d << s[kV], a, s[kThetaDot], theta_dd;
  return d;
}

State NonlinearPlant::step(const State& s, double force_n, double duration_s) const {
  return step(s, force_n, duration_s, fixed_rope());
}

State NonlinearPlant::step(const State& s, double force_n, double duration_s,
                           const RopeMotion& rope) const {
  if (!(duration_s > 0.0)) return s;
  const int n = static_cast<int>(std::ceil(duration_s / kMaxSubstep_s - 1e-9));
  const double h = duration_s / n;
  State y = s;
  for (int i = 0; i < n; ++i) {
    // The rope at the stages of substep i (exact for the held acceleration).
    const double t0 = i * h;
    const RopeMotion r0 = rope.at(t0), r_half = rope.at(t0 + 0.5 * h), r1 = rope.at(t0 + h);
    const State k1 = derivative(y, force_n, r0);
    const State k2 = derivative(y + 0.5 * h * k1, force_n, r_half);
    const State k3 = derivative(y + 0.5 * h * k2, force_n, r_half);
    const State k4 = derivative(y + h * k3, force_n, r1);
    y += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return y;
}

double NonlinearPlant::force_for_acceleration(const State& s, double a) const {
  return force_for_acceleration(s, a, fixed_rope());
}

double NonlinearPlant::force_for_acceleration(const State& s, double a,
                                              const RopeMotion& rope) const {
  const double M = p_.trolley_mass_kg, m = p_.payload_mass_kg, l = rope.length_m,
               g = p_.gravity_mps2;
  const double st = std::sin(s[kTheta]), ct = std::cos(s[kTheta]);
  const double td = s[kThetaDot];
  return a * (M + m * st * st) - m * g * st * ct - m * l * td * td * st + m * rope.accel_mps2 * st;
}

double NonlinearPlant::energy(const State& s) const {
  const double M = p_.trolley_mass_kg, m = p_.payload_mass_kg, l = p_.rope_length_m,
               g = p_.gravity_mps2;
  const double v = s[kV], td = s[kThetaDot], ct = std::cos(s[kTheta]);
  return 0.5 * (M + m) * v * v + m * l * v * td * ct + 0.5 * m * l * l * td * td +
         m * g * l * (1.0 - ct);
}

double NonlinearPlant::momentum(const State& s) const {
  const double M = p_.trolley_mass_kg, m = p_.payload_mass_kg, l = p_.rope_length_m;
  return (M + m) * s[kV] + m * l * s[kThetaDot] * std::cos(s[kTheta]);
}

double NonlinearPlant::momentum(const State& s, const RopeMotion& rope) const {
  const double M = p_.trolley_mass_kg, m = p_.payload_mass_kg, l = rope.length_m;
  return (M + m) * s[kV] +
         m * (rope.speed_mps * std::sin(s[kTheta]) + l * s[kThetaDot] * std::cos(s[kTheta]));
}

double NonlinearPlant::payload_position(const State& s) const {
  return s[kX] + p_.rope_length_m * std::sin(s[kTheta]);
}

double speed_loop_acceleration(const DriveParams& d, double setpoint_mps, double v_mps,
                               double previous_accel_mps2, double dt_s) {
  if (!(dt_s > 0.0)) return previous_accel_mps2;
  // The lag, exact at the ticks: v(t + h) = u - (u - v) exp(-h / tau).
  const double wanted = (setpoint_mps - v_mps) * -std::expm1(-dt_s / d.speed_lag_s) / dt_s;
  const double limited = std::clamp(wanted, -d.accel_limit_mps2, d.accel_limit_mps2);
  const double slew = d.jerk_limit_mps3 * dt_s;
  return previous_accel_mps2 + std::clamp(limited - previous_accel_mps2, -slew, slew);
}

DrivenPlant::DrivenPlant(const CraneParams& params, const State& initial)
    : plant_(params), state_(initial), rope_(plant_.fixed_rope()) {}

void DrivenPlant::reset(const State& s) {
  state_ = s;
  accel_ = 0.0;
  force_n_ = 0.0;
  if (has_hoist_) {
    hoist_.reset(hoist_start_m_);
    hoist_time_s_ = 0.0;
    rope_ = hoist_.now();
  }
}

void DrivenPlant::set_hoist(HoistMotion hoist) {
  hoist_ = std::move(hoist);
  has_hoist_ = true;
  hoist_start_m_ = hoist_.now().length_m;
  hoist_time_s_ = 0.0;
  rope_ = hoist_.now();
}

RopeMotion DrivenPlant::next_rope(double dt_s) {
  if (!has_hoist_) return rope_;
  const RopeMotion r = hoist_.tick(hoist_time_s_, dt_s);
  hoist_time_s_ += dt_s;
  return r;
}

void DrivenPlant::tick_force(double force_n, double dt_s) {
  const double f = std::clamp(force_n, -params().force_max_n, params().force_max_n);
  const RopeMotion r = next_rope(dt_s);
  force_n_ = f;
  accel_ = plant_.trolley_acceleration(state_, f, r);
  state_ = plant_.step(state_, f, dt_s, r);
  if (has_hoist_) rope_ = hoist_.now();
}

void DrivenPlant::tick_speed(double setpoint_mps, double dt_s) {
  if (!(dt_s > 0.0)) return;
  const RopeMotion r = next_rope(dt_s);
  const double a = speed_loop_acceleration(params().drive, setpoint_mps, state_[kV], accel_, dt_s);
  // The torque the speed loop sets for that acceleration, held over the tick
  // (a digital drive's torque setpoint per servo tick), within the drive's
  // torque limit: beyond it the trolley gets what F_max gives.
  double f = plant_.force_for_acceleration(state_, a, r);
  const double f_max = params().force_max_n;
  accel_ = a;
  if (std::abs(f) > f_max) {
    f = std::copysign(f_max, f);
    accel_ = plant_.trolley_acceleration(state_, f, r);
  }
  force_n_ = f;
  state_ = plant_.step(state_, f, dt_s, r);
  if (has_hoist_) rope_ = hoist_.now();
}

void DrivenPlant::advance(double command, double duration_s) {
  if (!(duration_s > 0.0)) return;
  const int n = static_cast<int>(std::ceil(duration_s / NonlinearPlant::kMaxSubstep_s - 1e-9));
  const double h = duration_s / n;
  const bool speed = params().velocity_mode();
  for (int i = 0; i < n; ++i) {
    if (speed) {
      tick_speed(command, h);
    } else {
      tick_force(command, h);
    }
  }
}

}  // namespace craned
