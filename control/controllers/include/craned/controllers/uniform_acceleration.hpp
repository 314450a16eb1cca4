// UniformAcceleration ("ua"): the paper's uniform-acceleration scheme, used
// both for normal motion towards a target and for braking.
//
// The reference is a trapezoidal velocity profile (acceleration accel_mps2,
// cruise at v_max) whose every change of acceleration is ramped linearly over
// ramp_swing_periods swing periods 2 pi / omega, omega = sqrt((M+m) g / (l M)).
// A ramp over exactly one swing period has no spectral content at omega, so
// the manoeuvre leaves no residual swing, and the swing never exceeds the
// quasi-static a/g (0.0204 rad at 0.2 m/s^2) instead of the 2 a / g a step
// excites. When the speed change is too small to reach accel_mps2 within one
// ramp the peak acceleration is lowered (triangular acceleration).
//
// The profile is tracked by a velocity loop on the centre-of-mass velocity
// v_cm = momentum / (M + m), whose dynamics are exactly dv_cm/dt = F / (M+m)
// on the nonlinear plant: F = (M+m) a_ref + K_v (v_ref - v_cm) (+ position
// feedback when positioning), clamped to |F| <= F_max. Feeding back v_cm
// rather than the trolley speed leaves the swing dynamics as planned.
//
// Velocity mode (CraneParams::drive): the profile is planned on the trolley
// speed and sent as the drive's speed setpoint, ahead by the speed loop's
// lag: u = v_ref + tau a_ref (+ position feedback when positioning), with
// the setpoint's initial acceleration (u - v) / tau kept within the drive's
// accel_limit. The swing frequency is then sqrt(g / l) (the trolley follows
// the profile whatever the payload does), and the ramps last that period.
//
// Threads: construction at start-up; set_target/start/step in the real-time
// cycle (no allocation).
#pragma once

#include <array>

#include "craned/controllers/controller.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/model/crane_params.hpp"

namespace craned {

class UniformAcceleration final : public NominalController {
 public:
  enum class Mode { kPositioning, kBraking };

  UniformAcceleration(const CraneParams& crane, const UniformAccelerationConfig& config, Mode mode);

  const char* name() const override { return "ua"; }
  /// Positioning: plans a rest-to-rest move from the state's position to the
  /// target. Braking: plans the deceleration from the state's velocity to 0.
  void start(const State& state, double t_s) override;
  double step(const State& state, double t_s) override;
  StepInfo last_step() const override { return info_; }
  CommandKind command_kind() const override { return kind_; }
  void set_target(double x_target_m) override { target_m_ = x_target_m; }
  double target() const override { return target_m_; }

  /// Duration of one acceleration ramp, s.
  double ramp_time_s() const { return ramp_s_; }
  /// Reference at time `t_s` (from start()): acceleration, velocity, position.
  struct Reference {
    double a_mps2 = 0.0;
    double v_mps = 0.0;
    double x_m = 0.0;
  };
  Reference reference(double t_s) const;
  /// Total duration of the planned profile, s.
  double profile_duration_s() const;

 private:
  /// A piece of the acceleration profile: a goes linearly from a0 to a1.
  struct Segment {
    double duration_s = 0.0;
    double a0 = 0.0, a1 = 0.0;
    double v_start = 0.0, x_start = 0.0;  // filled by finish_profile()
  };
  void clear_profile(double v0, double x0);
  void add_segment(double duration_s, double a0, double a1);
  /// Plans one speed change dv (signed) at the configured limits.
  void add_speed_change(double dv);

  CraneParams crane_;
  UniformAccelerationConfig config_;
  Mode mode_;
  CommandKind kind_ = CommandKind::kForce;
  double ramp_s_ = 0.0;
  double target_m_ = 0.0;
  double t0_s_ = 0.0;
  std::array<Segment, 8> segments_{};
  int segment_count_ = 0;
  double v0_ = 0.0, x0_ = 0.0;
  StepInfo info_;
};

}  // namespace craned
