#include "craned/daemon/delay_compensator.hpp"

#include <limits>
#include <stdexcept>

namespace craned::daemon {

DelayCompensator::DelayCompensator(const CraneParams& crane, const DelayCompensationConfig& config)
    : config_(config),
      continuous_(linearise(crane)),
      delay_ns_(drivers::from_seconds(config.actuation_delay_s)),
      max_horizon_ns_(drivers::from_seconds(config.max_horizon_s)) {
  if (!(config.actuation_delay_s >= 0.0 && config.actuation_delay_s <= 0.1) ||
      !(config.max_horizon_s > 0.0 && config.max_horizon_s <= 0.5)) {
    throw std::invalid_argument(
        "DelayCompensator: actuation_delay_s must be in [0, 0.1], max_horizon_s in (0, 0.5]");
  }
}

void DelayCompensator::record(TimeNs t, double force_n) {
  forces_.push(Entry{acting_time(t), force_n});
}

double DelayCompensator::force_at(TimeNs t) const {
  for (int age = 0; age < forces_.size(); ++age) {
    if (forces_.at(age).acting_ns <= t) return forces_.at(age).force_n;
  }
  // Before every remembered command: the oldest one kept (0 before any).
  return forces_.full() ? forces_.at(forces_.size() - 1).force_n : 0.0;
}

void DelayCompensator::record_drive_sample(TimeNs stamp, double x_m, double v_mps) {
  if (samples_.size() > 0 && stamp <= samples_.at(0).stamp_ns) return;
  samples_.push(DriveSample{stamp, x_m, v_mps});
}

namespace {
// Cubic Hermite on [a.stamp, b.stamp] with the end speeds.
template <class Sample>
double hermite(const Sample& a, const Sample& b, TimeNs t) {
  const double h = drivers::to_seconds(b.stamp_ns - a.stamp_ns);
  const double s = drivers::to_seconds(t - a.stamp_ns) / h;
  const double s2 = s * s, s3 = s2 * s;
  return (2 * s3 - 3 * s2 + 1) * a.x_m + (s3 - 2 * s2 + s) * h * a.v_mps +
         (-2 * s3 + 3 * s2) * b.x_m + (s3 - s2) * h * b.v_mps;
}
}  // namespace

double DelayCompensator::trolley_x_at(TimeNs t, TimeNs now, double x_now, double v_now) const {
  if (samples_.size() == 0) return std::numeric_limits<double>::quiet_NaN();
  const DriveSample& newest = samples_.at(0);
  if (t >= newest.stamp_ns) {
    if (now <= newest.stamp_ns || t >= now) {
      return x_now + v_now * drivers::to_seconds(t - now);
    }
    return hermite(newest, DriveSample{now, x_now, v_now}, t);
  }
  for (int age = 1; age < samples_.size(); ++age) {
    const DriveSample& a = samples_.at(age);
    if (a.stamp_ns <= t) return hermite(a, samples_.at(age - 1), t);
  }
  const DriveSample& oldest = samples_.at(samples_.size() - 1);
  return oldest.x_m - oldest.v_mps * drivers::to_seconds(oldest.stamp_ns - t);
}

double DelayCompensator::trolley_v_at(TimeNs t) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (samples_.size() == 0 || t > samples_.at(0).stamp_ns) return nan;
  if (t == samples_.at(0).stamp_ns) return samples_.at(0).v_mps;
  for (int age = 1; age < samples_.size(); ++age) {
    const DriveSample& a = samples_.at(age);
    if (a.stamp_ns <= t) {
      const DriveSample& b = samples_.at(age - 1);
      const double span = static_cast<double>(b.stamp_ns - a.stamp_ns);
      return a.v_mps + (b.v_mps - a.v_mps) * static_cast<double>(t - a.stamp_ns) / span;
    }
  }
  return nan;
}

State DelayCompensator::carry(const State& s, TimeNs from, TimeNs to) {
  if (!config_.enabled || to <= from) return s;
  if (to - from > max_horizon_ns_) {
    ++horizon_limited_;
    from = to - max_horizon_ns_;
  }
  State out = s;
  for_each_piece(from, to, [&](double dt_s, double force_n) {
    if (dt_s <= 0.0) return;
    const LinearModel d = zoh_step(continuous_, dt_s);
    out = d.A * out + d.B * force_n;
  });
  return out;
}

State DelayCompensator::align(const State& s, TimeNs drive_stamp, TimeNs swing_stamp, TimeNs to) {
  if (!config_.enabled) return s;
  const State from_drive = carry(s, drive_stamp, to);
  const State from_swing = carry(s, swing_stamp, to);
  return make_state(from_drive(kX), from_drive(kV), from_swing(kTheta), from_swing(kThetaDot));
}

}  // namespace craned::daemon
