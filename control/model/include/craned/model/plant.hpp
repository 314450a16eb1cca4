// The nonlinear trolley-pendulum plant of the paper, eqs. (1)-(4), integrated
// with fixed-step RK4, and the crane with its travel drive (DrivenPlant):
// the one plant that crane-brake, crane-move, crane-scenario, the learning
// and the simulated world run. Every controller is judged on it, not on its
// own linear model.
#pragma once

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

class NonlinearPlant {
 public:
  /// Longest RK4 substep, s.
  static constexpr double kMaxSubstep_s = 1e-3;

  explicit NonlinearPlant(const CraneParams& params) : p_(params) {}

  /// d/dt [x, v, theta, theta_dot] for trolley force `force_n`, eqs. (3)-(4).
  State derivative(const State& s, double force_n) const;
  /// Trolley acceleration, eq. (3), m/s^2.
  double trolley_acceleration(const State& s, double force_n) const;
  /// Advances `s` by `duration_s` with the force held, in RK4 substeps of at
  /// most kMaxSubstep_s. Allocation-free.
  State step(const State& s, double force_n, double duration_s) const;

  /// The force on the trolley that gives it acceleration `accel_mps2` in
  /// state `s` (eq. 3 solved for F), N.
  double force_for_acceleration(const State& s, double accel_mps2) const;

  /// Total mechanical energy (J), potential measured from the payload at rest.
  double energy(const State& s) const;
  /// Horizontal momentum of trolley and payload (kg m/s).
  double momentum(const State& s) const;
  /// Horizontal payload position x + l sin(theta), m.
  double payload_position(const State& s) const;

  const CraneParams& params() const { return p_; }

 private:
  CraneParams p_;
};

/// One servo tick of a speed-controlled drive (DriveParams, velocity mode):
/// the trolley acceleration the drive applies over the next tick of `dt_s`,
/// from the speed setpoint, the trolley speed and the acceleration applied
/// over the last tick. The loop asks for a* = (u - v) (1 - exp(-h / tau)) / h
/// (the first-order lag, exact at the ticks), clipped to +-accel_limit; the
/// applied acceleration moves towards a* by at most jerk_limit h. The force
/// limit is the caller's (NonlinearPlant::force_for_acceleration). Shared by
/// DrivenPlant and the simulated drive (drivers/sim), so that the offline
/// tools and the daemon's simulated world run the same inverter. RT.
double speed_loop_acceleration(const DriveParams& drive, double setpoint_mps, double v_mps,
                               double previous_accel_mps2, double dt_s);

/// The crane with its travel drive (CraneParams::drive), as a stateful
/// simulation: the command is held over advance()'s duration, and the drive
/// runs in servo ticks of at most NonlinearPlant::kMaxSubstep_s (1 ms), as a
/// digital drive does.
///
///   force mode:    the command is the trolley force (N), clipped to
///                  +-force_max_n;
///   velocity mode: the command is the speed setpoint (m/s) of the drive's
///                  speed loop. Each tick of length h the loop asks for the
///                  acceleration a* = (u - v) (1 - exp(-h / tau)) / h (the
///                  first-order lag, exact at the ticks), clipped to
///                  +-accel_limit; the applied acceleration moves towards a*
///                  by at most jerk_limit h (the jerk limit); if holding it
///                  needs more than force_max_n, the force saturates there
///                  and the trolley gets what that force gives (eq. 3).
///                  The force that gives the acceleration at the tick's
///                  start is held over the tick (the drive's torque
///                  setpoint per servo tick), as the simulated drive does.
///
/// Ticks driven by a force (tick_force) are possible in either mode: a
/// drive that is off lets the trolley coast (force 0).
///
/// Threads: any; advance() and the tick calls are allocation-free (RT).
class DrivenPlant {
 public:
  explicit DrivenPlant(const CraneParams& params, const State& initial = State::Zero());

  /// Puts the crane in `s` with the drive at zero acceleration.
  void reset(const State& s);
  /// Holds `command` (force_n or speed setpoint m/s, by the drive mode) for
  /// `duration_s`, in ticks of at most 1 ms.
  void advance(double command, double duration_s);
  /// One tick of `dt_s` (<= 1 ms advised) with the force held.
  void tick_force(double force_n, double dt_s);
  /// One tick of `dt_s` of the speed loop towards `setpoint_mps`.
  void tick_speed(double setpoint_mps, double dt_s);

  const State& state() const { return state_; }
  /// The force on the trolley during the last tick (in velocity mode: what
  /// the drive needed at the tick's start), N.
  double force_n() const { return force_n_; }
  /// The trolley acceleration the drive applied during the last tick
  /// (velocity mode; in force mode at the tick's start), m/s^2.
  double acceleration_mps2() const { return accel_; }
  const NonlinearPlant& plant() const { return plant_; }
  const CraneParams& params() const { return plant_.params(); }

 private:
  NonlinearPlant plant_;
  State state_;
  double accel_ = 0.0;
  double force_n_ = 0.0;
};

}  // namespace craned
