// Latency-aware state for the controllers. A sample is already old when the
// cycle reads it, and the force the cycle computes acts on the trolley only
// after the solve, the CAN frame and the drive's own dead time. A controller
// that rides the swing limit (the braking MPC) then plans from a state that
// no longer exists and applies each force late, and the swing overshoots its
// constraint (docs/drivers.md: up to 0.75 mrad at 3-17 ms of I/O in UML).
//
// The compensator carries the measured state forward with the linear model
// (control/model zoh_step, exact zero-order hold) and the forces that really
// act in between:
//
//   * x, v from the drive's sample stamp, theta, theta_dot from the swing
//     observer's time (the encoder's stamp), each to the cycle's time;
//   * then the whole state to the actuation time t_act = t_solve +
//     actuation_delay_s, when the new force takes over from the last one.
//
// Forces are a history of the commands with the time each acts
// (command time + actuation_delay_s), so a carry over several periods (a
// stale stream) integrates each period's own force. The delay is a constant
// from the configuration (measured on the crane: docs/drivers.md); sample
// ages come from the drivers' stamps every cycle.
//
// The other way round, for the lidar: trolley_x_at(stamp) is where the
// trolley was when a scan was taken, from the drive samples kept and the
// present carried state (cubic Hermite between the two around the stamp:
// exact at constant acceleration), so a scan older or newer than the drive's
// sample is placed right while the trolley brakes.
//
// A carry longer than max_horizon_s (a stream stale for longer than the
// staleness monitors allow) is done over max_horizon_s only and counted in
// horizon_limited(): the monitors fault the stream before that matters.
//
// `enabled: false` only stops the carrying (carry() and align() return the
// state as sampled, and the controllers plan from it, as craned did before);
// the force history, the observer's prediction to the encoder's stamps and
// trolley_x_at() for the lidar work either way.
//
// YAML (`loop.delay_compensation`, every key required when the section is there):
//   enabled: true
//   actuation_delay_s: 0.0   # solve + CAN + the drive's dead time, s, [0, 0.1]
//   max_horizon_s: 0.25      # (0, 0.5]
//
// Threads: constructed at start-up; every other call is real-time
// (fixed-size, allocation-free).
#pragma once

#include <array>
#include <cstdint>

#include "craned/drivers/types.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/model/linear_model.hpp"
#include "craned/model/state.hpp"
#include "craned/rt/history.hpp"

namespace craned::daemon {

using drivers::TimeNs;

struct DelayCompensationConfig {
  bool enabled = true;
  double actuation_delay_s = 0.0;
  double max_horizon_s = 0.25;
};

class DelayCompensator {
 public:
  /// Commands remembered: 16 periods (0.8 s at 20 Hz) > max_horizon_s.
  static constexpr int kHistory = 16;

  DelayCompensator(const CraneParams& crane, const DelayCompensationConfig& config);

  /// `force_n` was commanded (or is applied by the drive itself) at `t`; it
  /// acts from acting_time(t). Times must not go back.
  void record(TimeNs t, double force_n);
  /// When a force commanded at `t` acts.
  TimeNs acting_time(TimeNs t) const { return t + delay_ns_; }
  /// The force acting at `t` (0 before the first record).
  double force_at(TimeNs t) const;

  /// Calls fn(dt_s, force_n) for each constant-force piece of [from, to),
  /// in order; nothing when to <= from.
  template <class Fn>
  void for_each_piece(TimeNs from, TimeNs to, Fn&& fn) const;

  /// `s` at `from`, carried to `to` with the forces acting in between.
  /// Disabled: `s` unchanged.
  State carry(const State& s, TimeNs from, TimeNs to);
  /// x, v of `s` sampled at `drive_stamp`, theta and theta_dot at
  /// `swing_stamp`: each block carried to `to` (the other block taken as it
  /// is; the error is second order in the stamps' difference).
  State align(const State& s, TimeNs drive_stamp, TimeNs swing_stamp, TimeNs to);

  /// A fresh drive sample (stamps must not go back; a repeated stamp is ignored).
  void record_drive_sample(TimeNs stamp, double x_m, double v_mps);
  /// The trolley's speed at `t`, linear between the drive samples kept; NaN
  /// outside them (before the oldest, after the newest). RT.
  double trolley_v_at(TimeNs t) const;
  /// The trolley's x at `t` from the drive samples kept and, after the
  /// newest, the present state (x_now, v_now at `now`: carried by the
  /// model); before the oldest, back at its speed. NaN before any sample.
  double trolley_x_at(TimeNs t, TimeNs now, double x_now, double v_now) const;

  bool enabled() const { return config_.enabled; }
  const DelayCompensationConfig& config() const { return config_; }
  /// Carries cut to max_horizon_s so far.
  std::uint64_t horizon_limited() const { return horizon_limited_; }

 private:
  struct Entry {
    TimeNs acting_ns;
    double force_n;
  };
  struct DriveSample {
    TimeNs stamp_ns;
    double x_m;
    double v_mps;
  };

  DelayCompensationConfig config_;
  LinearModel continuous_;
  TimeNs delay_ns_;
  TimeNs max_horizon_ns_;
  rt::History<Entry, kHistory> forces_;
  rt::History<DriveSample, kHistory> samples_;
  std::uint64_t horizon_limited_ = 0;
};

template <class Fn>
void DelayCompensator::for_each_piece(TimeNs from, TimeNs to, Fn&& fn) const {
  if (to <= from) return;
  // The oldest entry acting after `from` starts the first boundary.
  int age = forces_.size() - 1;
  while (age >= 0 && forces_.at(age).acting_ns <= from) --age;
  TimeNs t = from;
  double f = force_at(from);
  for (; age >= 0 && forces_.at(age).acting_ns < to; --age) {
    const Entry& e = forces_.at(age);
    fn(drivers::to_seconds(e.acting_ns - t), f);
    t = e.acting_ns;
    f = e.force_n;
  }
  fn(drivers::to_seconds(to - t), f);
}

}  // namespace craned::daemon
