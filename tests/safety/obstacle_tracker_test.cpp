// ObstacleTracker: alpha-beta filter with a gate.
#include "craned/safety/obstacle_tracker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace craned::safety;

namespace {
constexpr double kT = 0.05;
/// A measurement `d` ahead of the trolley, which stood at `x` at the stamp.
ObstacleMeasurement at(double d, double stamp, double x = 0.0) {
  return {true, d, stamp, x};
}
}  // namespace

TEST(ObstacleTracker, StationaryObstacleWithNoiseHasNearZeroVelocity) {
  ObstacleTracker tr{TrackerSettings{}};
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.005);
  ObstacleEstimate e;
  // The trolley moves at 0.2 m/s towards an obstacle standing at 1.2 m.
  for (int k = 0; k < 200; ++k) {
    const double t = k * kT, x = 0.2 * t;
    e = tr.update(t, x, at(1.2 - x + noise(rng), t, x));
  }
  ASSERT_TRUE(e.present);
  EXPECT_NEAR(e.velocity_mps, 0.0, 0.03);
  EXPECT_NEAR(e.position_m, 1.2, 0.01);
  EXPECT_NEAR(e.distance_m, 1.2 - 0.2 * 199 * kT, 0.01);
}

TEST(ObstacleTracker, ApproachingObstacleVelocityIsEstimated) {
  ObstacleTracker tr{TrackerSettings{}};
  ObstacleEstimate e;
  for (int k = 0; k < 60; ++k) {
    const double t = k * kT;
    e = tr.update(t, 0.0, at(3.0 - 1.0 * t, t));  // walking at 1 m/s towards the crane
  }
  ASSERT_TRUE(e.present);
  EXPECT_NEAR(e.velocity_mps, -1.0, 0.01);
  EXPECT_NEAR(e.distance_m, 3.0 - 59 * kT, 0.01);
}

TEST(ObstacleTracker, LatencyIsCompensatedToTheCycleTime) {
  ObstacleTracker tr{TrackerSettings{}};
  ObstacleEstimate e;
  const double latency = 0.1;
  for (int k = 2; k < 60; ++k) {
    const double t = k * kT, stamp = t - latency;
    e = tr.update(t, 0.0, at(3.0 - 1.0 * stamp, stamp));
  }
  EXPECT_NEAR(e.distance_m, 3.0 - 59 * kT, 0.01);  // where it is now, not where it was seen
}

TEST(ObstacleTracker, SpuriousJumpIsGated) {
  ObstacleTracker tr{TrackerSettings{}};
  ObstacleEstimate e;
  int k = 0;
  for (; k < 20; ++k) e = tr.update(k * kT, 0.0, at(2.0, k * kT));
  // One reflection at 0.5 m: rejected, the track stays at 2 m.
  e = tr.update(k * kT, 0.0, at(0.5, k * kT));
  EXPECT_TRUE(e.gated);
  EXPECT_NEAR(e.distance_m, 2.0, 1e-6);
  EXPECT_NEAR(e.velocity_mps, 0.0, 1e-6);
  ++k;
  e = tr.update(k * kT, 0.0, at(2.0, k * kT));
  EXPECT_FALSE(e.gated);
  EXPECT_NEAR(e.distance_m, 2.0, 1e-6);
}

TEST(ObstacleTracker, PersistentJumpRestartsTheTrack) {
  ObstacleTracker tr{TrackerSettings{}};  // reacquire_count = 2
  ObstacleEstimate e;
  int k = 0;
  for (; k < 20; ++k) e = tr.update(k * kT, 0.0, at(2.0, k * kT));
  e = tr.update(k * kT, 0.0, at(0.8, k * kT));  // a person steps in at 0.8 m
  EXPECT_TRUE(e.gated);
  ++k;
  e = tr.update(k * kT, 0.0, at(0.8, k * kT));
  EXPECT_TRUE(e.restarted);
  EXPECT_FALSE(e.gated);
  EXPECT_NEAR(e.distance_m, 0.8, 1e-9);
}

TEST(ObstacleTracker, RepeatedStampIsNotUsedTwiceAndTheTrackIsDroppedAfterCoasting) {
  TrackerSettings s;
  s.coast_time_s = 0.2;
  ObstacleTracker tr{s};
  ObstacleEstimate e;
  for (int k = 0; k < 10; ++k) e = tr.update(k * kT, 0.0, at(2.0 - 0.5 * k * kT, k * kT));
  const double v = e.velocity_mps;
  // The lidar repeats its last scan: the filter coasts on its prediction.
  e = tr.update(10 * kT, 0.0, at(2.0 - 0.5 * 9 * kT, 9 * kT));
  EXPECT_TRUE(e.present);
  EXPECT_DOUBLE_EQ(e.velocity_mps, v);
  EXPECT_NEAR(e.distance_m, 2.0 - 0.5 * 10 * kT, 1e-3);
  // Nothing seen any more: coasts for 0.2 s after the last stamp, then dropped.
  e = tr.update(12 * kT, 0.0, ObstacleMeasurement{});
  EXPECT_TRUE(e.present);
  e = tr.update(14 * kT, 0.0, ObstacleMeasurement{});
  EXPECT_FALSE(e.present);
}

namespace {
// A trolley braking at 1 m/s^2 from 0.3 m/s towards an obstacle standing at
// 1.2 m, seen by scans `age(k)` old. The caller places each scan with the
// trolley's x at the stamp, exact or (`extrapolate`) carried back from the
// cycle at the present speed. Returns the track at the end.
ObstacleEstimate brake_towards_a_standing_obstacle(bool extrapolate, double (*age)(int)) {
  ObstacleTracker tr{TrackerSettings{}};
  auto x_at = [](double t) { return t < 0.3 ? 0.3 * t - 0.5 * t * t : 0.045; };
  auto v_at = [](double t) { return t < 0.3 ? 0.3 - t : 0.0; };
  ObstacleEstimate e;
  for (int k = 4; k <= 6; ++k) {  // the braking cycles: 0.20-0.30 s
    const double t = k * kT, stamp = t - age(k);
    const double x_stamp = extrapolate ? x_at(t) - v_at(t) * (t - stamp) : x_at(stamp);
    e = tr.update(t, x_at(t), at(1.2 - x_at(stamp), stamp, x_stamp));
  }
  return e;
}
double steady_100ms(int) {
  return 0.1;
}
double growing_staler(int k) {
  return 0.02 * k;
}  // 80, 100, 120 ms
}  // namespace

TEST(ObstacleTracker, AnOldScanWhileTheTrolleyBrakesStaysWhereTheObstacleStands) {
  // The trolley's x at the stamp: exact whatever the scan's age.
  for (auto age : {steady_100ms, growing_staler}) {
    const ObstacleEstimate e = brake_towards_a_standing_obstacle(false, age);
    ASSERT_TRUE(e.present);
    EXPECT_NEAR(e.position_m, 1.2, 1e-9);
    EXPECT_NEAR(e.velocity_mps, 0.0, 1e-9);
  }
  // Extrapolating back at the present speed places it too far while the
  // trolley brakes (optimistic), and a scan growing staler makes it recede:
  // why every caller passes the x it had at the stamp.
  const ObstacleEstimate steady = brake_towards_a_standing_obstacle(true, steady_100ms);
  EXPECT_GT(steady.position_m, 1.2 + 0.004);
  const ObstacleEstimate staler = brake_towards_a_standing_obstacle(true, growing_staler);
  EXPECT_GT(staler.velocity_mps, 0.02) << "seems to move away from the crane";
}
