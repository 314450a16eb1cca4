#include "craned/safety/obstacle_tracker.hpp"

#include <algorithm>
#include <cmath>

namespace craned::safety {

ObstacleTracker::ObstacleTracker(const TrackerSettings& s) : s_(s) {
  // The least n whose growing-memory beta_n = 6 / (n (n + 1)) is down to beta.
  steady_samples_ = 2;
  while (steady_samples_ < 1000 && 6.0 / (steady_samples_ * (steady_samples_ + 1.0)) > s_.beta) {
    ++steady_samples_;
  }
}

double ObstacleTracker::reported_velocity() const {
  if (samples_ >= steady_samples_) return velocity_;
  if (samples_ < 2) return 0.0;
  const double sigma_v = std::sqrt(std::max(p_vv_, 0.0));
  return std::abs(velocity_) > s_.velocity_significance * sigma_v ? velocity_ : 0.0;
}

void ObstacleTracker::reset() {
  tracking_ = false;
  have_last_stamp_ = false;
  outliers_ = 0;
  samples_ = 0;
}

void ObstacleTracker::start_track(double z, double stamp, double velocity, int samples,
                                  double span_s) {
  tracking_ = true;
  position_ = z;
  velocity_ = std::clamp(velocity, -s_.max_speed_mps, s_.max_speed_mps);
  stamp_ = stamp;
  outliers_ = 0;
  samples_ = samples;
  const double r = s_.range_noise_m * s_.range_noise_m;
  p_pp_ = r;
  p_pv_ = samples >= 2 && span_s > 0.0 ? r / span_s : 0.0;
  p_vv_ = samples >= 2 && span_s > 0.0 ? 2.0 * r / (span_s * span_s) : 0.0;
}

ObstacleEstimate ObstacleTracker::update(double t_s, double trolley_x_m,
                                         const ObstacleMeasurement& m) {
  ObstacleEstimate out;
  const bool fresh = m.present && (!have_last_stamp_ || m.stamp_s > last_stamp_);
  if (fresh) {
    have_last_stamp_ = true;
    last_stamp_ = m.stamp_s;
    // Where the obstacle was at the stamp, in the world frame.
    const double z = m.trolley_x_m + m.distance_m;
    if (!tracking_) {
      start_track(z, m.stamp_s, 0.0, 1, 0.0);
      out.restarted = true;
    } else {
      const double dt = m.stamp_s - stamp_;
      const double predicted = position_ + velocity_ * dt;
      const double innovation = z - predicted;
      if (std::abs(innovation) <= s_.gate_m || s_.reacquire_count <= 1) {
        if (std::abs(innovation) > s_.gate_m) {  // gate disabled: a jump restarts the track
          start_track(z, m.stamp_s, 0.0, 1, 0.0);
          out.restarted = true;
        } else {
          // Growing-memory gains (the least-squares line through the track's
          // measurements so far) until they fall to the steady alpha, beta:
          // n = 2 is the two-point start, and a (re)started track's velocity
          // settles in a few scans instead of carrying the two-point noise.
          // A measurement less than min_velocity_interval_s after the last
          // one (another scanner's scan of the same person a millisecond
          // later) corrects the position only: beta / dt would blow its
          // noise up into a velocity.
          const bool velocity_update = dt >= s_.min_velocity_interval_s;
          const double n = velocity_update ? samples_ + 1.0 : std::max(samples_, 1) + 0.0;
          const double alpha = std::max(s_.alpha, 2.0 * (2.0 * n - 1.0) / (n * (n + 1.0)));
          const double beta = velocity_update ? std::max(s_.beta, 6.0 / (n * (n + 1.0))) : 0.0;
          const double b = dt > 0.0 ? beta / dt : 0.0;
          position_ = predicted + alpha * innovation;
          velocity_ += b * innovation;
          // The covariance through the same step (prediction over dt, then
          // the gains alpha, b = beta / dt on a measurement of variance r).
          const double r = s_.range_noise_m * s_.range_noise_m;
          const double pp = p_pp_ + 2.0 * dt * p_pv_ + dt * dt * p_vv_;
          const double pv = p_pv_ + dt * p_vv_;
          const double vv = p_vv_;
          p_pp_ = (1.0 - alpha) * (1.0 - alpha) * pp + alpha * alpha * r;
          p_pv_ = (1.0 - alpha) * (pv - b * pp) + alpha * b * r;
          p_vv_ = vv - 2.0 * b * pv + b * b * pp + b * b * r;
          velocity_ = std::clamp(velocity_, -s_.max_speed_mps, s_.max_speed_mps);
          stamp_ = m.stamp_s;
          if (velocity_update) ++samples_;
          outliers_ = 0;
        }
      } else {
        out.gated = true;
        // Does this outlier agree with the previous one (a real new obstacle)?
        const double since = m.stamp_s - outlier_stamp_;
        const bool agrees =
            outliers_ > 0 && std::abs(z - outlier_z_) <= s_.gate_m + s_.max_speed_mps * since;
        const double implied_velocity =
            outliers_ > 0 && since > 0.0 ? (z - outlier_z_) / since : 0.0;
        const double previous_outlier_stamp = outlier_stamp_;
        outliers_ = agrees ? outliers_ + 1 : 1;
        outlier_z_ = z;
        outlier_stamp_ = m.stamp_s;
        if (outliers_ >= s_.reacquire_count) {
          // The line through the last two outliers: a two-measurement track.
          const bool two = outliers_ >= 2 && since >= s_.min_velocity_interval_s && since > 0.0;
          start_track(z, m.stamp_s, two ? implied_velocity : 0.0, two ? 2 : 1,
                      two ? m.stamp_s - previous_outlier_stamp : 0.0);
          out.restarted = true;
          out.gated = false;
        }
      }
    }
  }
  // Nothing accepted for too long (absent, stale or only outliers): drop.
  if (tracking_ && t_s - stamp_ > s_.coast_time_s) tracking_ = false;
  if (!tracking_) {
    outliers_ = 0;
    return out;
  }
  out.present = true;
  out.settling = samples_ < steady_samples_;
  out.velocity_mps = reported_velocity();
  out.position_m = position_ + out.velocity_mps * (t_s - stamp_);
  out.distance_m = out.position_m - trolley_x_m;
  return out;
}

ObstacleMeasurement fuse_measurements(const ObstacleMeasurement* measurements, std::size_t count,
                                      double direction, double same_object_m) {
  const double dir = direction < 0.0 ? -1.0 : 1.0;
  auto usable = [](const ObstacleMeasurement& m) {
    return m.present && std::isfinite(m.distance_m) && std::isfinite(m.trolley_x_m) &&
           std::isfinite(m.stamp_s);
  };
  auto ahead = [dir](const ObstacleMeasurement& m) { return dir * m.trolley_x_m + m.distance_m; };
  const ObstacleMeasurement* nearest = nullptr;
  for (std::size_t i = 0; i < count; ++i) {
    const ObstacleMeasurement& m = measurements[i];
    if (usable(m) && (nearest == nullptr || ahead(m) < ahead(*nearest))) nearest = &m;
  }
  if (nearest == nullptr) return ObstacleMeasurement{};
  const double nearest_at = ahead(*nearest);
  const ObstacleMeasurement* chosen = nearest;
  for (std::size_t i = 0; i < count; ++i) {
    const ObstacleMeasurement& m = measurements[i];
    if (usable(m) && ahead(m) <= nearest_at + same_object_m && m.stamp_s > chosen->stamp_s) {
      chosen = &m;
    }
  }
  return *chosen;
}

}  // namespace craned::safety
