// The nonlinear trolley-pendulum plant of the paper, eqs. (1)-(4), integrated
// with fixed-step RK4, with the rope length either fixed (crane.rope_length_m)
// or a prescribed input l(t) from the hoist (RopeMotion: the l' and l''
// terms, craned/model/hoist.hpp and docs/control.md), and the crane with its travel drive
// (DrivenPlant): the one plant that crane-brake, crane-move, crane-scenario, the learning and the
// simulated world run. Every controller is judged on it, not on its own linear model.
#pragma once

#include "craned/model/crane_params.hpp"
#include "craned/model/hoist.hpp"
#include "craned/model/state.hpp"

namespace craned {

/// Every call without a RopeMotion is the fixed rope of crane.rope_length_m
/// (the same numbers, bit for bit, as before the hoist existed); with one, the
/// rope is `rope` (its acceleration held over a step()).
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

  /// The same with the rope moving: `rope` at the start, its acceleration
  /// held over `duration_s` (the length at each RK4 stage is exact for it).
  State derivative(const State& s, double force_n, const RopeMotion& rope) const;
  double trolley_acceleration(const State& s, double force_n, const RopeMotion& rope) const;
  State step(const State& s, double force_n, double duration_s, const RopeMotion& rope) const;

  /// The force on the trolley that gives it acceleration `accel_mps2` in
  /// state `s` (eq. 3 solved for F), N.
  double force_for_acceleration(const State& s, double accel_mps2) const;
  double force_for_acceleration(const State& s, double accel_mps2, const RopeMotion& rope) const;
  /// Horizontal momentum (M + m) v + m d/dt(l sin theta) with the rope moving:
  /// conserved with no force on the trolley, hoisting or not (the rope's pull
  /// is internal).
  double momentum(const State& s, const RopeMotion& rope) const;
  /// The fixed rope (crane.rope_length_m).
  RopeMotion fixed_rope() const { return RopeMotion::fixed(p_.rope_length_m); }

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
/// The rope: fixed at crane.rope_length_m, or, after set_hoist(), the hoist
/// runs its profile tick by tick alongside (its clock is the time since
/// set_hoist() or the last reset()).
///
/// Threads: any; advance() and the tick calls are allocation-free (RT);
/// set_hoist() allocates (start-up).
class DrivenPlant {
 public:
  explicit DrivenPlant(const CraneParams& params, const State& initial = State::Zero());

  /// Puts the crane in `s` with the drive at zero acceleration (and the
  /// hoist, if any, back at its start length and time 0).
  void reset(const State& s);
  /// Lets `hoist` make the rope length from now on (time 0 now).
  void set_hoist(HoistMotion hoist);
  /// The rope at the latest tick (the fixed rope without a hoist).
  const RopeMotion& rope() const { return rope_; }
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
  /// The rope over the next tick of `dt_s`; advances the hoist's clock.
  RopeMotion next_rope(double dt_s);

  NonlinearPlant plant_;
  State state_;
  double accel_ = 0.0;
  double force_n_ = 0.0;
  bool has_hoist_ = false;
  HoistMotion hoist_;
  double hoist_start_m_ = 0.0;
  double hoist_time_s_ = 0.0;
  RopeMotion rope_;
};

}  // namespace craned
