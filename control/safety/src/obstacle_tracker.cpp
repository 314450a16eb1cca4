#include "craned/safety/obstacle_tracker.hpp"

#include <algorithm>
#include <cmath>

namespace craned::safety {

void ObstacleTracker::reset() {
  tracking_ = false;
  have_last_stamp_ = false;
  outliers_ = 0;
  samples_ = 0;
}

void ObstacleTracker::start_track(double z, double stamp, double velocity) {
  tracking_ = true;
  position_ = z;
  velocity_ = std::clamp(velocity, -s_.max_speed_mps, s_.max_speed_mps);
  stamp_ = stamp;
  outliers_ = 0;
  samples_ = 1;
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
      start_track(z, m.stamp_s, 0.0);
      out.restarted = true;
    } else {
      const double dt = m.stamp_s - stamp_;
      const double predicted = position_ + velocity_ * dt;
      const double innovation = z - predicted;
      if (std::abs(innovation) <= s_.gate_m || s_.reacquire_count <= 1) {
        if (std::abs(innovation) > s_.gate_m) {  // gate disabled: a jump restarts the track
          start_track(z, m.stamp_s, 0.0);
          out.restarted = true;
        } else {
          if (samples_ == 1) {  // second measurement: two-point start
            velocity_ = (z - position_) / dt;
            position_ = z;
          } else {
            position_ = predicted + s_.alpha * innovation;
            velocity_ += s_.beta / dt * innovation;
          }
          velocity_ = std::clamp(velocity_, -s_.max_speed_mps, s_.max_speed_mps);
          stamp_ = m.stamp_s;
          ++samples_;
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
        outliers_ = agrees ? outliers_ + 1 : 1;
        outlier_z_ = z;
        outlier_stamp_ = m.stamp_s;
        if (outliers_ >= s_.reacquire_count) {
          start_track(z, m.stamp_s, implied_velocity);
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
  out.velocity_mps = velocity_;
  out.position_m = position_ + velocity_ * (t_s - stamp_);
  out.distance_m = out.position_m - trolley_x_m;
  return out;
}

}  // namespace craned::safety
