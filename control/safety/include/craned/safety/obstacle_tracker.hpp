// Tracks the nearest obstacle in the payload's corridor from the lidar's
// distance measurements: an alpha-beta filter on the obstacle's position in
// the world frame (x of the trolley at the measurement's stamp plus the
// measured distance), with an innovation gate against spurious jumps.
//
//   * The trolley's x at the stamp comes with the measurement
//     (ObstacleMeasurement::trolley_x_m: the daemon's from its drive
//     samples, the scenario runner's from its trace). Extrapolating back as
//     x - v (t_s - stamp) instead is wrong while the trolley brakes: an old
//     scan then makes a standing obstacle seem farther (by a (t_s - stamp)^2
//     / 2), and a scan growing staler makes it seem to recede.
//
//   * A measurement whose innovation exceeds gate_m is rejected (gated). When
//     reacquire_count consecutive rejected measurements agree with each other
//     (a real new obstacle, e.g. a person stepping in), the track restarts on
//     them. So a real jump is followed after reacquire_count - 1 extra
//     measurements; reacquire_count = 1 disables the gate.
//   * A repeated stamp (the lidar had nothing new) is not used twice.
//   * Without an accepted measurement for coast_time_s (counted from its
//     stamp: absent, stale or only outliers) the track coasts, then is dropped.
//     coast_time_s must exceed the sensor latency plus its period.
//   * A track starts with the least-squares gains of n measurements
//     (alpha_n = 2 (2n - 1) / (n (n + 1)), beta_n = 6 / (n (n + 1)); n = 2 is
//     the two-point start) and uses max(alpha_n, alpha), max(beta_n, beta):
//     a reappearing obstacle's velocity settles within a few scans.
//   * Settling: while those gains are above the steady ones (the first
//     n_steady = the least n with 6 / (n (n + 1)) <= beta measurements of a
//     track; 8 for beta = 0.1), the velocity is reported only when it is
//     significant: |v| > velocity_significance * sigma_v, sigma_v the
//     standard deviation the filter's velocity would have for an obstacle
//     standing still, measured with noise range_noise_m: its error
//     covariance, propagated through the very gains and intervals used (so
//     dropped scans and uneven stamps are counted; for n evenly spaced scans
//     it is the least-squares slope's, range_noise_m sqrt(12 / (n (n^2 - 1)))
//     / T, sqrt(2) range_noise_m / T for two). Below it the velocity reported
//     (and used to predict the position to t_s) is 0: a standing person who
//     reappears after an occlusion, dropped scans or a gap is not read as
//     approaching or receding from the noise of two or three scans (the
//     two-point start alone gives sigma_v = 0.11 m/s for 3 mm of noise at
//     25 Hz), while a person walking in at 1.6 m/s is far above it from the
//     second scan (5 sigma_v = 0.53 m/s there) and is braked for as early
//     as before. A slow walker is reported a few scans later (0.5 m/s: from
//     the third scan at 3 mm, the seventh at 10 mm). After settling the
//     estimate is the steady alpha-beta filter's, reported as it is (the
//     long hold's standing person: unbiased, sigma_v ~ 9 mm/s at 3 mm). The
//     test is symmetric: a false approach costs availability, a false
//     recession shortens the zone.
//   * Several scanners feed one track (fuse_measurements below), so two
//     accepted measurements may be a millisecond apart: one closer than
//     min_velocity_interval_s to the last corrects the position only (and
//     two agreeing outliers that close restart the track at velocity 0),
//     since beta / dt would turn its noise into a velocity.
//   * The velocity estimate is limited to +-max_speed_mps.
// Output is predicted to the cycle time t_s.
//
// Threads: real-time cycle; fixed size, allocation-free.
#pragma once

#include <cstddef>

namespace craned::safety {

struct TrackerSettings {
  double alpha = 0.5;                  ///< position gain, (0, 1]
  double beta = 0.1;                   ///< velocity gain, (0, 2)
  double gate_m = 0.3;                 ///< innovation gate
  int reacquire_count = 2;             ///< consecutive agreeing outliers that restart the track
  double coast_time_s = 0.25;          ///< keep a track this long without measurements
  double max_speed_mps = 2.0;          ///< |obstacle velocity| limit (ISO 13855 walking: 1.6)
  double range_noise_m = 0.005;        ///< 1-sigma noise of a measured distance (settling test)
  double velocity_significance = 5.0;  ///< settling: report |v| above this many sigma_v
  /// A measurement closer than this to the last accepted one (several
  /// scanners: scans of the same person a millisecond apart) corrects the
  /// position only, never the velocity.
  double min_velocity_interval_s = 0.02;
};

struct ObstacleMeasurement {
  bool present = false;      ///< an obstacle is in the corridor ahead
  double distance_m = 0.0;   ///< from the trolley position x to its nearest point
  double stamp_s = 0.0;      ///< when it was measured (same clock as the cycle)
  double trolley_x_m = 0.0;  ///< the trolley's x at stamp_s
};

struct ObstacleEstimate {
  bool present = false;
  double position_m = 0.0;    ///< world frame, at t_s
  double distance_m = 0.0;    ///< position_m - trolley x at t_s
  double velocity_mps = 0.0;  ///< world frame, +x away from the crane
  bool gated = false;         ///< this cycle's measurement was rejected
  bool restarted = false;     ///< the track (re)started this cycle
  bool settling = false;      ///< the track is settling (velocity reported only when significant)
};

class ObstacleTracker {
 public:
  explicit ObstacleTracker(const TrackerSettings& s);

  /// t_s: cycle time; trolley_x_m: the trolley's x at t_s.
  ObstacleEstimate update(double t_s, double trolley_x_m, const ObstacleMeasurement& m);
  void reset();
  const TrackerSettings& settings() const { return s_; }

 private:
  /// A track on `samples` measurements (1, or 2 for two agreeing outliers
  /// `span_s` apart) whose least-squares line ends at z, velocity.
  void start_track(double z, double stamp, double velocity, int samples, double span_s);
  /// The velocity to report: 0 while settling unless significant.
  double reported_velocity() const;

  TrackerSettings s_;
  bool tracking_ = false;
  double position_ = 0.0;  // world position at stamp_
  double velocity_ = 0.0;
  double stamp_ = 0.0;  // time of the last accepted measurement
  bool have_last_stamp_ = false;
  double last_stamp_ = 0.0;  // the last stamp seen (accepted or not)
  int outliers_ = 0;
  double outlier_z_ = 0.0;
  double outlier_stamp_ = 0.0;
  int samples_ = 0;  // accepted measurements in this track
  // The error covariance of (position_, velocity_) for a standing obstacle
  // measured with noise range_noise_m (the settling test's sigma_v).
  double p_pp_ = 0.0, p_pv_ = 0.0, p_vv_ = 0.0;
  int steady_samples_ = 2;  // n_steady: settling ends here
};

/// Several scanners' newest measurements of one corridor fused into the one
/// the tracker takes this cycle. RT (no allocation).
///
/// `direction` (+1 / -1) is the way distance_m counts; each measurement is
/// placed in the world by its own stamp (direction * trolley_x_m +
/// distance_m: where the obstacle was when that scan was taken), so scans of
/// different ages compare where the obstacle stood, not where the trolley
/// happened to be. The nearest present one wins. Among those within
/// `same_object_m` of it (the same object seen by another scanner, from
/// another place or at another time) the one with the newest stamp is taken:
/// every new scan of the nearest object reaches the tracker, and a scanner
/// whose newest scan is old (a longer period, latency, frozen until its
/// monitor trips) never masks a newer one of the same object (the tracker
/// takes a stamp once: nearest-wins alone would leave it coasting on the old
/// stamp). An object farther than `same_object_m` behind the nearest never
/// replaces it, so the track does not jump between objects. Non-finite
/// measurements are ignored. None present: present = false.
ObstacleMeasurement fuse_measurements(const ObstacleMeasurement* measurements, std::size_t count,
                                      double direction, double same_object_m);

}  // namespace craned::safety
