#include "craned/daemon/state_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace craned::daemon {
namespace {

constexpr TimeNs kMaxPredictionStepNs = drivers::from_seconds(kMaxPredictionStep_s);

TimeNs silence_tolerated(double period_s, const FreshnessLimits& f) {
  const TimeNs t = drivers::from_seconds(period_s * (f.max_stale_cycles + 1)) + f.max_age_ns;
  return std::min(t, kMaxPredictionStepNs);
}

bool finite(const State& s) {
  return s.allFinite();
}

}  // namespace

StateEstimatorLimits StateEstimatorLimits::from_staleness(double period_s,
                                                          const FreshnessLimits& swing,
                                                          const FreshnessLimits& drive) {
  StateEstimatorLimits l;
  l.swing_max_gap_ns = silence_tolerated(period_s, swing);
  l.drive_max_gap_ns = silence_tolerated(period_s, drive);
  return l;
}

StateEstimator::StateEstimator(const CraneParams& crane, const SwingObserverConfig& observer,
                               const DelayCompensationConfig& compensation,
                               const StateEstimatorLimits& limits)
    : limits_(limits), observer_(crane, observer), compensator_(crane, compensation) {
  velocity_mode_ = crane.velocity_mode();
  auto in_range = [](TimeNs t) { return t > 0 && t <= kMaxPredictionStepNs; };
  if (!in_range(limits.swing_max_gap_ns) || !in_range(limits.drive_max_gap_ns)) {
    throw std::invalid_argument("StateEstimator: the gap bounds must be in (0, 1] s");
  }
}

bool StateEstimator::swing_step_plausible(double theta_rad, double max_step_rad) const {
  return !have_theta_ || std::abs(theta_rad - last_theta_sample_) <= max_step_rad;
}

void StateEstimator::take_swing(TimeNs now, const drivers::SwingSample& swing) {
  const double theta = swing.theta_rad;
  have_theta_ = true;
  last_theta_sample_ = theta;
  const TimeNs stamp = std::min(swing.header.stamp_ns, now);
  if (!observer_initialised_) {
    observer_.reset(theta, 0.0);
    observer_initialised_ = true;
    observer_time_ns_ = stamp;
    return;
  }
  const bool broken =
      !std::isfinite(observer_.theta_rad()) || !std::isfinite(observer_.theta_dot_radps());
  if (broken || stamp - observer_time_ns_ > limits_.swing_max_gap_ns) {
    // Never predict across a gap: start again from the fresh sample.
    observer_.reset(theta, 0.0);
    observer_time_ns_ = stamp;
    ++reinitialisations_;
    return;
  }
  if (stamp > observer_time_ns_) {
    // Each piece is shorter than the gap bound (<= 1 s).
    // With a speed-controlled drive the swing's input is the trolley's
    // acceleration: over each piece, the drive's measured speed change
    // (exact, whatever its speed loop did), else what its loop makes of the
    // command (SwingObserver::input_for).
    TimeNs t = observer_time_ns_;
    compensator_.for_each_piece(observer_time_ns_, stamp, [this, &t](double dt_s, double force_n) {
      double input = force_n;
      if (velocity_mode_ && dt_s > 0.0) {
        const TimeNs end = t + drivers::from_seconds(dt_s);
        const double v0 = compensator_.trolley_v_at(t), v1 = compensator_.trolley_v_at(end);
        input = std::isfinite(v0) && std::isfinite(v1) ? (v1 - v0) / dt_s
                                                       : observer_.input_for(force_n, v_mps_, dt_s);
        t = end;
      }
      observer_.predict(dt_s, input);
    });
  }
  observer_.correct(theta);  // same stamp as before: no time to predict over
  observer_time_ns_ = std::max(stamp, observer_time_ns_);
}

void StateEstimator::update(TimeNs now, const drivers::SwingSample& swing, bool swing_fresh,
                            const drivers::DriveFeedback& drive, bool drive_fresh) {
  now_ = now;
  if (drive_fresh && std::isfinite(drive.position_m) && std::isfinite(drive.velocity_mps)) {
    x_m_ = drive.position_m;
    v_mps_ = drive.velocity_mps;
    drive_stamp_ns_ = std::min(drive.header.stamp_ns, now);
    have_drive_sample_ = true;
    compensator_.record_drive_sample(drive_stamp_ns_, x_m_, v_mps_);
  }
  if (swing_fresh && std::isfinite(swing.theta_rad)) take_swing(now, swing);

  // x, v carried from the drive's stamp, theta, theta_dot from the encoder's.
  const State estimate =
      make_state(x_m_, v_mps_, observer_.theta_rad(), observer_.theta_dot_radps());
  state_ = compensator_.align(estimate, drive_time(), swing_time(), now);
}

bool StateEstimator::valid() const {
  return observer_initialised_ && have_drive_sample_ && finite(state_) &&
         now_ - observer_time_ns_ <= limits_.swing_max_gap_ns &&
         now_ - drive_stamp_ns_ <= limits_.drive_max_gap_ns;
}

void StateEstimator::record_force(TimeNs t, double force_n) {
  if (!std::isfinite(force_n)) {
    ++non_finite_forces_;
    force_n = 0.0;
  }
  compensator_.record(t, force_n);
}

double StateEstimator::trolley_x_at(TimeNs stamp) const {
  if (!have_drive_sample_) return state_(kX);
  return compensator_.trolley_x_at(stamp, now_, state_(kX), state_(kV));
}

}  // namespace craned::daemon
