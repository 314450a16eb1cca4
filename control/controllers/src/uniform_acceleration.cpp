#include "craned/controllers/uniform_acceleration.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace craned {

UniformAcceleration::UniformAcceleration(const CraneParams& crane,
                                         const UniformAccelerationConfig& config, Mode mode)
    : crane_(crane), config_(config), mode_(mode), kind_(command_kind_for(crane)) {
  ramp_s_ = config_.ramp_swing_periods * 2.0 * std::numbers::pi / crane_.swing_frequency_radps();
  clear_profile(0.0, 0.0);
}

void UniformAcceleration::clear_profile(double v0, double x0) {
  segment_count_ = 0;
  v0_ = v0;
  x0_ = x0;
}

void UniformAcceleration::add_segment(double duration_s, double a0, double a1) {
  if (!(duration_s > 0.0) || segment_count_ >= static_cast<int>(segments_.size())) return;
  Segment& s = segments_[static_cast<std::size_t>(segment_count_)];
  s.duration_s = duration_s;
  s.a0 = a0;
  s.a1 = a1;
  if (segment_count_ == 0) {
    s.v_start = v0_;
    s.x_start = x0_;
  } else {
    const Segment& p = segments_[static_cast<std::size_t>(segment_count_ - 1)];
    const double d = p.duration_s;
    // a linear in time: v gains the mean acceleration, x the exact cubic term.
    s.v_start = p.v_start + 0.5 * (p.a0 + p.a1) * d;
    s.x_start = p.x_start + p.v_start * d + (p.a0 / 3.0 + p.a1 / 6.0) * d * d;
  }
  ++segment_count_;
}

void UniformAcceleration::add_speed_change(double dv) {
  const double s = dv >= 0.0 ? 1.0 : -1.0;
  const double mag = std::abs(dv);
  if (mag <= 0.0) return;
  const double a = config_.accel_mps2;
  if (ramp_s_ <= 1e-9) {
    add_segment(mag / a, s * a, s * a);
    return;
  }
  // Ramp up, hold, ramp down; a lower peak when the hold would be negative.
  const double a_peak = std::min(a, mag / ramp_s_);
  const double hold = std::max(0.0, mag / a_peak - ramp_s_);
  add_segment(ramp_s_, 0.0, s * a_peak);
  add_segment(hold, s * a_peak, s * a_peak);
  add_segment(ramp_s_, s * a_peak, 0.0);
}

UniformAcceleration::Reference UniformAcceleration::reference(double t_s) const {
  Reference r;
  r.v_mps = v0_;
  r.x_m = x0_;
  double t = std::max(0.0, t_s);
  for (int i = 0; i < segment_count_; ++i) {
    const Segment& s = segments_[static_cast<std::size_t>(i)];
    const double d = s.duration_s;
    if (t <= d) {
      const double j = (s.a1 - s.a0) / d;
      r.a_mps2 = s.a0 + j * t;
      r.v_mps = s.v_start + s.a0 * t + 0.5 * j * t * t;
      r.x_m = s.x_start + s.v_start * t + 0.5 * s.a0 * t * t + j * t * t * t / 6.0;
      return r;
    }
    t -= d;
    r.a_mps2 = 0.0;
    r.v_mps = s.v_start + 0.5 * (s.a0 + s.a1) * d;
    r.x_m = s.x_start + s.v_start * d + (s.a0 / 3.0 + s.a1 / 6.0) * d * d;
  }
  r.x_m += r.v_mps * t;  // after the profile: constant speed (0 at its end)
  return r;
}

double UniformAcceleration::profile_duration_s() const {
  double d = 0.0;
  for (int i = 0; i < segment_count_; ++i) d += segments_[static_cast<std::size_t>(i)].duration_s;
  return d;
}

namespace {
// The tracked position and velocity: the centre of mass of trolley plus
// payload in force mode (its dynamics are exactly F / (M + m)); the trolley
// itself in velocity mode (the drive's speed loop moves it).
double com_position(const CraneParams& p, const State& s) {
  if (p.velocity_mode()) return s[kX];
  const double mass = p.trolley_mass_kg + p.payload_mass_kg;
  return s[kX] + p.payload_mass_kg * p.rope_length_m * std::sin(s[kTheta]) / mass;
}
double com_velocity(const CraneParams& p, const State& s) {
  if (p.velocity_mode()) return s[kV];
  const double mass = p.trolley_mass_kg + p.payload_mass_kg;
  return s[kV] + p.payload_mass_kg * p.rope_length_m * s[kThetaDot] * std::cos(s[kTheta]) / mass;
}
}  // namespace

void UniformAcceleration::start(const State& state, double t_s) {
  t0_s_ = t_s;
  info_ = {};
  const double v_cm = com_velocity(crane_, state);
  const double x_cm = com_position(crane_, state);
  if (mode_ == Mode::kBraking) {
    clear_profile(v_cm, x_cm);
    add_speed_change(-v_cm);
    return;
  }
  // Positioning: rest-to-rest over distance D, cruising at the highest speed
  // V <= v_max for which the ramps fit: D(V) = V (2 tau + hold(V)).
  clear_profile(0.0, x_cm);
  const double dist = target_m_ - x_cm;
  const double s = dist >= 0.0 ? 1.0 : -1.0;
  const double mag = std::abs(dist);
  const double a = config_.accel_mps2;
  auto distance_at = [&](double v) {
    if (ramp_s_ <= 1e-9) return v * v / a;
    const double hold = std::max(0.0, v / std::min(a, v / ramp_s_) - ramp_s_);
    return v * (2.0 * ramp_s_ + hold);
  };
  double v_cruise = crane_.v_max_mps;
  double cruise_s = 0.0;
  if (distance_at(v_cruise) <= mag) {
    cruise_s = (mag - distance_at(v_cruise)) / v_cruise;
  } else {
    double lo = 0.0, hi = v_cruise;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (distance_at(mid) < mag ? lo : hi) = mid;
    }
    v_cruise = lo;
  }
  add_speed_change(s * v_cruise);
  add_segment(cruise_s, 0.0, 0.0);
  add_speed_change(-s * v_cruise);
}

double UniformAcceleration::step(const State& state, double t_s) {
  const double t = t_s - t0_s_;
  const double mass = crane_.trolley_mass_kg + crane_.payload_mass_kg;
  const Reference ref = reference(t);
  // Feed-forward with the mean reference acceleration over the coming period.
  const double a_ff = reference(t + 0.5 * crane_.period_s).a_mps2;
  double v_cmd = ref.v_mps;
  const bool profile_done = t >= profile_duration_s();
  const double amplitude = crane_.swing_amplitude_rad(state[kTheta], state[kThetaDot]);
  bool at_rest = profile_done && std::abs(state[kV]) < config_.rest_velocity_mps;
  if (mode_ == Mode::kPositioning) {
    v_cmd += config_.position_gain_per_s * (ref.x_m - com_position(crane_, state));
    at_rest = at_rest && std::abs(state[kX] - target_m_) < config_.arrive_tolerance_m &&
              amplitude < config_.rest_swing_rad;
  }
  info_ = {};
  info_.at_rest = at_rest;
  if (kind_ == CommandKind::kVelocity) {
    // The setpoint leads the profile by the lag; its initial acceleration
    // stays within the drive's limit.
    const double tau = crane_.drive.speed_lag_s;
    const double reach = tau * crane_.drive.accel_limit_mps2;
    const double u = v_cmd + tau * a_ff;
    const double cap = std::max(crane_.v_max_mps, std::abs(v0_));
    return std::clamp(std::clamp(u, state[kV] - reach, state[kV] + reach), -cap, cap);
  }
  double force =
      mass * a_ff + config_.velocity_gain_n_per_mps * (v_cmd - com_velocity(crane_, state));
  force = std::clamp(force, -crane_.force_max_n, crane_.force_max_n);
  return force;
}

}  // namespace craned
