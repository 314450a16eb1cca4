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
//   * The velocity estimate is limited to +-max_speed_mps.
// Output is predicted to the cycle time t_s.
//
// Threads: real-time cycle; fixed size, allocation-free.
#pragma once

namespace craned::safety {

struct TrackerSettings {
  double alpha = 0.5;          ///< position gain, (0, 1]
  double beta = 0.1;           ///< velocity gain, (0, 2)
  double gate_m = 0.3;         ///< innovation gate
  int reacquire_count = 2;     ///< consecutive agreeing outliers that restart the track
  double coast_time_s = 0.25;  ///< keep a track this long without measurements
  double max_speed_mps = 2.0;  ///< |obstacle velocity| limit (ISO 13855 walking: 1.6)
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
};

class ObstacleTracker {
 public:
  explicit ObstacleTracker(const TrackerSettings& s) : s_(s) {}

  /// t_s: cycle time; trolley_x_m: the trolley's x at t_s.
  ObstacleEstimate update(double t_s, double trolley_x_m, const ObstacleMeasurement& m);
  void reset();
  const TrackerSettings& settings() const { return s_; }

 private:
  void start_track(double z, double stamp, double velocity);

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
};

}  // namespace craned::safety
