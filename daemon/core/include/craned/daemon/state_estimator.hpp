// The control loop's state estimate [x, v, theta, theta_dot], in one place:
//
//   * x, v: the drive's newest fresh sample, taken as it is;
//   * theta, theta_dot: the swing observer (swing_observer.hpp), predicted to
//     each fresh encoder sample's own stamp with the forces that acted in
//     between and corrected with the sample;
//   * the force history, the drive samples and the carrying of each block
//     from its own stamp to the cycle's time and on to the actuation time
//     (DelayCompensator, delay_compensator.hpp).
//
// It never predicts across a gap. When a fresh swing sample comes more than
// swing_max_gap after the estimate's time (a stalled thread, a stream that
// was stale for long, the process stopped), the observer is re-initialised
// from that sample (theta = the sample, theta_dot = 0, as at start-up)
// instead of predicted over the whole gap. Every time step it predicts over
// is at most the gap bound, which is at most kMaxPredictionStep_s (1 s, the
// range of zoh_step()); carries to the cycle's and the actuation time are cut
// to the compensator's max_horizon_s. A non-finite sample or force never
// enters it (a non-finite sample is ignored, a non-finite force is recorded
// as 0 N and counted), and an estimate that became non-finite is
// re-initialised from the next fresh sample.
//
// valid() says whether the estimate may be controlled on: both streams have
// delivered, the state is finite, and neither stream's newest sample is older
// than its gap bound. The bounds come from the staleness limits
// (StateEstimatorLimits::from_staleness): the longest silence a stream's
// FreshnessMonitor tolerates before it trips, (max_stale_cycles + 1) periods
// plus max_age, never more than 1 s.
//
// Threads: constructed at start-up; everything else runs in the real-time
// cycle (fixed size, allocation-free, no locks).
#pragma once

#include <cstdint>

#include "craned/daemon/delay_compensator.hpp"
#include "craned/daemon/sample_monitor.hpp"
#include "craned/daemon/swing_observer.hpp"
#include "craned/drivers/types.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned::daemon {

/// The longest time step the estimator hands the swing observer (zoh_step's range).
inline constexpr double kMaxPredictionStep_s = 1.0;

struct StateEstimatorLimits {
  /// A fresh swing sample later than this after the estimate's time
  /// re-initialises the observer; also the oldest swing sample still valid.
  TimeNs swing_max_gap_ns = 260'000'000;
  /// The oldest drive sample the estimate is still valid with.
  TimeNs drive_max_gap_ns = 260'000'000;

  /// (max_stale_cycles + 1) * period + max_age of each stream, capped at
  /// kMaxPredictionStep_s: the silence its monitor tolerates before tripping.
  static StateEstimatorLimits from_staleness(double period_s, const FreshnessLimits& swing,
                                             const FreshnessLimits& drive);
};

class StateEstimator {
 public:
  /// Throws std::invalid_argument when a bound is not in (0, 1 s].
  StateEstimator(const CraneParams& crane, const SwingObserverConfig& observer,
                 const DelayCompensationConfig& compensation, const StateEstimatorLimits& limits);

  /// RT. Whether `theta_rad` is within `max_step_rad` of the last fresh
  /// sample (true before the first one): the encoder's plausibility check.
  bool swing_step_plausible(double theta_rad, double max_step_rad) const;

  /// RT. One cycle at `now`: the drive sample when `drive_fresh`, the swing
  /// sample when `swing_fresh` (both judged by the loop's monitors), then the
  /// state carried to `now`. Stamps after `now` count as `now`.
  void update(TimeNs now, const drivers::SwingSample& swing, bool swing_fresh,
              const drivers::DriveFeedback& drive, bool drive_fresh);

  /// The state at the last update's `now` (each block carried from its stamp).
  const State& state() const { return state_; }
  /// RT. state() carried on to `t` (the actuation time) with the forces acting.
  State state_at(TimeNs t) { return compensator_.carry(state_, now_, t); }
  /// Finite, both streams seen, neither older than its bound.
  bool valid() const;

  /// RT. The force acting from compensator().acting_time(t) on (a non-finite
  /// force is recorded as 0 N and counted).
  void record_force(TimeNs t, double force_n);
  /// RT. Where the trolley was at `stamp` (a scan's time): from the drive
  /// samples kept and the present state; state()'s x before any drive sample.
  double trolley_x_at(TimeNs stamp) const;

  /// The drive's newest fresh sample (not carried) and whether there is one.
  double sampled_x_m() const { return x_m_; }
  double sampled_v_mps() const { return v_mps_; }
  bool has_drive_sample() const { return have_drive_sample_; }
  bool swing_initialised() const { return observer_initialised_; }
  /// When the drive's and the swing's estimates were sampled (`now` before any).
  TimeNs drive_time() const { return have_drive_sample_ ? drive_stamp_ns_ : now_; }
  TimeNs swing_time() const { return observer_initialised_ ? observer_time_ns_ : now_; }

  /// Re-initialisations of the swing observer after a gap, or a non-finite
  /// estimate (not counting the first initialisation).
  std::uint64_t reinitialisations() const { return reinitialisations_; }
  /// Non-finite forces recorded as 0 N.
  std::uint64_t non_finite_forces() const { return non_finite_forces_; }

  const StateEstimatorLimits& limits() const { return limits_; }
  const DelayCompensator& compensator() const { return compensator_; }
  DelayCompensator& compensator() { return compensator_; }
  const SwingObserver& observer() const { return observer_; }

 private:
  void take_swing(TimeNs now, const drivers::SwingSample& swing);

  StateEstimatorLimits limits_;
  SwingObserver observer_;
  DelayCompensator compensator_;
  TimeNs now_ = 0;
  State state_ = State::Zero();
  // Swing.
  bool velocity_mode_ =
      false;  ///< crane.drive.mode velocity: the swing's input is the acceleration
  bool observer_initialised_ = false;
  bool have_theta_ = false;
  double last_theta_sample_ = 0.0;
  TimeNs observer_time_ns_ = 0;  // the swing estimate's time (the encoder's stamp)
  // Drive.
  bool have_drive_sample_ = false;
  double x_m_ = 0.0, v_mps_ = 0.0;
  TimeNs drive_stamp_ns_ = 0;  // when x_m_, v_mps_ were sampled
  std::uint64_t reinitialisations_ = 0;
  std::uint64_t non_finite_forces_ = 0;
};

}  // namespace craned::daemon
