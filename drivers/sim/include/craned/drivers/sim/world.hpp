// The simulated crane hall: the nonlinear trolley-pendulum plant (RK4), the
// drive's power stage acting on it, walls and obstacles. ONE SimWorld is
// shared (std::shared_ptr) by the simulated encoder, lidar and trolley drive,
// so all three see the same crane.
//
// Time. The world is advanced lazily: every driver call first runs
// advance_to(now), which integrates from the last tick to `now` in fixed ticks
// of tick_s (the drive's servo period), with the force the power stage
// computes at each tick from the last command. Times are resolved to the tick
// grid (a query at `now` sees the state at the last tick <= now), so the
// trajectory depends only on the commands and the ticks they fall in, never on
// how often the drivers were read: many small advances give bit-for-bit the
// state of one long advance. Tick 0 is the world's epoch: start(epoch), or the
// time of the first advance_to(). Obstacle times are seconds after the epoch.
// Time never goes back: an earlier `now` is ignored.
//
// The last history_s of ticks are kept in a fixed-size ring so a sensor can
// report the state as it was latency_s ago.
//
// YAML (the `world:` mapping; every key optional; the crane's own parameters
// come from `crane:` and are passed to the constructor). The hall and the
// obstacles are the one world schema of craned (craned/world/world_layout.hpp:
// boxes and circles by their centre, motion, appear/disappear), shared with
// crane-scenario and sick-sim; SimWorld adds:
//
//   world:
//     tick_s: 0.001          # integration step and drive servo period, s, (0, 0.01]
//     history_s: 1.0         # how far back sensors may look, s (>= latency + sample period)
//     initial_state:         # the crane at the epoch (each key optional, default 0)
//       x_m: 0.0
//       v_mps: 0.0
//       theta_rad: 0.0
//       theta_dot_radps: 0.0
//     hall: {...}            # world_layout.hpp
//     obstacles: [...]       # world_layout.hpp
//     hoist:                 # the hoist's profile (craned/model/hoist.hpp; needs crane.hoist):
//       - {from_s: 2.0, speed_mps: 0.5, target_m: 6.0}   # s after the epoch, m/s, m
//
// The rope starts at crane.rope_length_m; without `hoist:` it keeps that
// length (the world as it always was, bit for bit). With it, the hoist runs
// the profile tick by tick (HoistMotion), the plant feels l, l' and l'', and
// rope_at() reports the length (for the simulated hoist encoder).
//
// Threads: construction, start(), reset(), add_obstacle() at start-up (they
// allocate). advance_to(), state_at(), cast_ray() and the actuator are RT:
// allocation-free. Not thread-safe: every sim driver must be called from the
// same (real-time) thread.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/types.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/model/hoist.hpp"
#include "craned/model/plant.hpp"
#include "craned/model/state.hpp"
#include "craned/world/world_layout.hpp"

namespace craned::drivers::sim {

using Obstacle = world::Obstacle;
using Hall = world::Hall;

/// The layout (has_hall, hall, obstacles) and the simulation's own settings.
struct SimWorldConfig : world::WorldLayout {
  double tick_s = 0.001;
  double history_s = 1.0;
  State initial_state = State::Zero();
  HoistProfile hoist;  ///< empty: the rope keeps crane.rope_length_m
};

/// Reads the `world:` mapping (strict; calls finish()). Throws
/// config::ConfigError. `hoist`: the crane's hoist (crane.hoist), which a
/// `world.hoist` profile needs and is checked against; the first form has
/// none (a profile is an error).
SimWorldConfig read_sim_world_config(config::MapReader& world_section);
SimWorldConfig read_sim_world_config(config::MapReader& world_section, const HoistParams& hoist);

/// The drive's power stage and its inner velocity loop, evaluated by the
/// world at every tick. Written by SimDrive; a test may write it directly.
struct Actuator {
  enum class Mode {
    kOff,        ///< no force: the trolley coasts
    kForce,      ///< force_n, clipped to +-force_limit_n
    kVelocity,   ///< the inverter's speed loop on the setpoint velocity_mps (speed_loop:
                 ///< lag, acceleration and jerk limits; craned::speed_loop_acceleration),
                 ///< its force within +-force_limit_n
    kQuickStop,  ///< P loop on a setpoint ramping to 0 at decel_mps2 (plus the ramp's
                 ///< feed-forward force), then holding 0
  };
  Mode mode = Mode::kOff;
  double force_n = 0.0;
  double velocity_mps = 0.0;      ///< kVelocity: setpoint; kQuickStop: the ramp's present setpoint
  double gain_n_per_mps = 400.0;  ///< velocity loop gain
  double decel_mps2 = 0.3;        ///< quick-stop ramp
  double feedforward_mass_kg = 0.0;  ///< the ramp's feed-forward force is this times decel_mps2
  double force_limit_n = 10.0;
  /// kVelocity: the drive's speed loop (mode ignored: speed_lag_s,
  /// accel_limit_mps2, jerk_limit_mps3) and the acceleration it applied over
  /// the last tick (reset to 0 when the power stage switches to kVelocity).
  DriveParams speed_loop;
  double accel_mps2 = 0.0;
  /// The crane (set by SimWorld): the force an acceleration needs.
  NonlinearPlant plant{CraneParams{}};
  /// The rope over the next tick (set by SimWorld before force_for()).
  RopeMotion rope = RopeMotion::fixed(CraneParams{}.rope_length_m);
  /// kQuickStop: once the ramp reached 0 and |v| <= rest_velocity_mps, switch
  /// the power off (kOff) at that tick and store its start in stopped_at_ns;
  /// false: hold the trolley at rest on the velocity loop.
  bool off_at_rest = true;
  double rest_velocity_mps = 0.01;
  TimeNs stopped_at_ns = 0;

  /// The force for the next tick of `dt_s` at `state` (advances the quick-stop ramp).
  double force_for(const State& state, double dt_s);

  /// Switches to the quick-stop ramp from `velocity_mps` (drops the forces in
  /// flight and the command deadline).
  void begin_quick_stop(double velocity_mps, bool off_at_rest);

  /// The drive's command watchdog (SimDrive's command_timeout_s). While the
  /// power stage follows commands (kForce, kVelocity), the first tick that
  /// starts at or after `command_deadline_ns` switches it to the quick-stop
  /// ramp from the velocity at that tick, and stores that tick's start in
  /// timed_out_at_ns. Checked by the world at every tick, so a long
  /// advance_to() (a stalled caller) stops at the right tick, not at the
  /// caller's next call. A timeout's quick stop then holds the trolley at
  /// rest (off_at_rest false): the simulated crane has no holding brake, and
  /// a coasting trolley would be pushed on by its swinging payload.
  /// kNoDeadline: off (the drive is not enabled).
  static constexpr TimeNs kNoDeadline = std::numeric_limits<TimeNs>::max();
  TimeNs command_deadline_ns = kNoDeadline;
  TimeNs timed_out_at_ns = kNoDeadline;  ///< kNoDeadline: no timeout since the last clear
  /// Called by the world before each tick starting at `tick_start_ns`, with
  /// the state then: the command deadline, and the end of a quick stop.
  void check_tick(TimeNs tick_start_ns, const State& state);

  /// Force commands in flight (a drive's dead time): each becomes force_n at
  /// the first tick that starts at or after its time. Fixed size; false when
  /// full (nothing is queued then).
  static constexpr int kMaxPending = 32;
  bool schedule_force(TimeNs at_ns, double force);
  /// Called by the world before each tick starting at `tick_start_ns`.
  void apply_due(TimeNs tick_start_ns);
  void clear_pending() { pending_count_ = 0; }
  int pending() const { return pending_count_; }

 private:
  struct PendingForce {
    TimeNs at_ns;
    double force_n;
  };
  PendingForce pending_[kMaxPending] = {};
  int pending_head_ = 0;  // oldest
  int pending_count_ = 0;
};

class SimWorld {
 public:
  /// Reads `world_section` (read_sim_world_config with crane.hoist).
  SimWorld(const CraneParams& crane, config::MapReader& world_section);
  SimWorld(const CraneParams& crane, SimWorldConfig config);

  /// Sets the epoch (tick 0) and puts the crane in its initial state.
  void start(TimeNs epoch);
  /// As start(), from `state`.
  void reset(TimeNs epoch, const State& state);
  bool started() const { return started_; }
  TimeNs epoch() const { return epoch_; }
  /// Adds an obstacle (start-up only: may allocate).
  void add_obstacle(const Obstacle& o) { config_.obstacles.push_back(o); }

  /// RT. Integrates to the last tick <= now (starts the world at `now` if needed).
  void advance_to(TimeNs now);
  /// RT. The state at the last tick <= t. `t` must not be ahead of the last
  /// advance_to(); a time older than the history gives the oldest state kept
  /// and counts in history_misses().
  const State& state_at(TimeNs t) const;
  /// RT. The force applied during the tick that ended at the last tick <= t, N.
  double force_at(TimeNs t) const;
  /// RT. The rope at the last tick <= t (length, speed; the acceleration of
  /// the tick that ended there). Older than the history: as state_at().
  const RopeMotion& rope_at(TimeNs t) const;
  /// RT. The rope at the latest tick.
  const RopeMotion& rope() const { return rope_; }
  bool hoisting() const { return hoist_.active(); }
  /// RT. The state at the latest tick.
  const State& state() const { return state_; }
  /// Time of the latest tick.
  TimeNs time() const { return epoch_ + tick_ * tick_ns_; }
  /// Seconds after the epoch.
  double seconds_since_epoch(TimeNs t) const { return to_seconds(t - epoch_); }

  /// RT. Distance from (ox, oy) along the direction `angle_rad` (world frame)
  /// to the first obstacle or wall present at time t_s (seconds after the
  /// epoch); +inf when the ray hits nothing. 0 when the origin is inside an
  /// obstacle. (world::WorldLayout::cast_ray.)
  double cast_ray(double ox_m, double oy_m, double angle_rad, double t_s) const {
    return config_.cast_ray(ox_m, oy_m, angle_rad, t_s);
  }

  Actuator& actuator() { return actuator_; }
  const Actuator& actuator() const { return actuator_; }

  const CraneParams& crane() const { return plant_.params(); }
  const NonlinearPlant& plant() const { return plant_; }
  const SimWorldConfig& config() const { return config_; }
  double tick_s() const { return config_.tick_s; }
  double history_s() const { return config_.history_s; }
  std::uint64_t history_misses() const { return history_misses_; }

 private:
  struct Entry {
    State state;
    double force_n;
    RopeMotion rope;
  };
  std::int64_t tick_index(TimeNs t) const;
  const Entry& entry_at(TimeNs t) const;

  NonlinearPlant plant_;
  SimWorldConfig config_;
  TimeNs tick_ns_;
  Actuator actuator_;
  bool started_ = false;
  TimeNs epoch_ = 0;
  std::int64_t tick_ = 0;  ///< latest tick
  State state_;
  HoistMotion hoist_;
  RopeMotion rope_;
  std::vector<Entry> ring_;  ///< sized at construction; entry for tick k at k % size
  mutable std::uint64_t history_misses_ = 0;
};

}  // namespace craned::drivers::sim
