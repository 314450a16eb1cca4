// ObstacleTracker: alpha-beta filter with a gate.
#include "craned/safety/obstacle_tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
  TrackerSettings s;
  s.range_noise_m = 0.0;  // noise-free scans: every velocity is significant
  ObstacleTracker tr{s};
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

// ------------------------------------------------------------ reappearance
namespace {
unsigned run_time_seed() {
  const char* env = std::getenv("CRANED_TEST_SEED");
  const unsigned seed = env != nullptr ? static_cast<unsigned>(std::strtoul(env, nullptr, 10))
                                       : std::random_device{}();
  std::printf("seed %u (rerun with CRANED_TEST_SEED=%u)\n", seed, seed);
  return seed;
}

/// The largest steady velocity noise of the filter for range noise `sigma`
/// and scan period `T`: the least-squares slope at the end of settling, or
/// the steady alpha-beta filter's (sigma / T sqrt(2 beta^2 / (alpha (4 - 2
/// alpha - beta)))), whichever is larger.
double steady_sigma_v(const TrackerSettings& s, double sigma, double T, int n_steady) {
  const double n = n_steady;
  const double ls = sigma * std::sqrt(12.0 * (n - 1.0) / (n * (n + 1.0))) / ((n - 1.0) * T);
  const double ab =
      sigma / T * std::sqrt(2.0 * s.beta * s.beta / (s.alpha * (4.0 - 2.0 * s.alpha - s.beta)));
  return std::max(ls, ab);
}
}  // namespace

// A person standing still, seen by a noisy scanner at its own period and
// latency, sampled by a 20 Hz cycle; some scans dropped at random, then the
// person unseen for a while (occluded, out of range or the scanner
// repeating its last scan), then seen again; the trolley standing or moving
// either way. The velocity the tracker reports never looks like walking:
// not before the gap, not at the reappearance (the issue's -0.063 m/s),
// not after. Randomised positions, speeds, noise, periods, gaps and kinds of
// gap over a seed chosen at run time.
TEST(ObstacleTracker, AStandingPersonWhoReappearsIsNotReadAsMoving) {
  std::mt19937 rng(run_time_seed());
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(rng);
  };
  constexpr double kCycle = 0.05;
  for (int trial = 0; trial < 40; ++trial) {
    TrackerSettings s;
    const double sigma = uniform(0.001, 0.01);
    s.range_noise_m = sigma;  // the scanner's noise, as configured
    const double T = uniform(0.03, 0.08), latency = uniform(0.0, 0.06);
    s.coast_time_s = std::max(0.25, latency + 2.0 * T);
    const double v_trolley = trial % 3 == 0 ? 0.0 : uniform(-0.3, 0.3);
    const double person = uniform(0.8, 5.0) + std::max(v_trolley, 0.0) * 9.0;
    const double gap_from = uniform(2.0, 3.0), gap_s = uniform(0.3, 3.0);
    const int gap_kind = static_cast<int>(rng() % 3);  // 0 absent, 1 repeated scan, 2 both
    const double drop = uniform(0.0, 0.15);
    std::normal_distribution<double> noise(0.0, sigma), x_noise(0.0, 1e-4);
    ObstacleTracker tr{s};
    int n_steady = 2;
    while (6.0 / (n_steady * (n_steady + 1.0)) > s.beta) ++n_steady;
    const double bound = 6.0 * steady_sigma_v(s, sigma, T, n_steady) + 0.002;
    SCOPED_TRACE("trial " + std::to_string(trial) + ": sigma " + std::to_string(sigma) + " T " +
                 std::to_string(T) + " latency " + std::to_string(latency) + " v " +
                 std::to_string(v_trolley) + " gap " + std::to_string(gap_s) + " s kind " +
                 std::to_string(gap_kind) + " drop " + std::to_string(drop));
    ObstacleMeasurement last{};
    double worst = 0.0, worst_after = 0.0;
    int restarts = 0, present_after = 0;
    const double reappear = gap_from + gap_s;
    for (int k = 0; k * kCycle < reappear + 3.0; ++k) {
      const double t = k * kCycle;
      const double stamp = std::floor((t - latency) / T) * T;
      ObstacleMeasurement m{};
      const bool in_gap = stamp >= gap_from && stamp < reappear;
      if (stamp >= 0.0 && stamp > last.stamp_s) {
        const bool dropped = uniform(0.0, 1.0) < drop;
        if (in_gap || dropped) {
          const bool repeat = gap_kind == 1 || (gap_kind == 2 && (k / 4) % 2 == 0);
          if (repeat && in_gap) m = last;  // the scanner repeats its last scan
        } else {
          const double x_stamp = v_trolley * stamp;
          m = {true, person - x_stamp + noise(rng), stamp, x_stamp + x_noise(rng)};
          last = m;
        }
      } else if (!in_gap) {
        m = last;  // no new scan this cycle: the same one again
      }
      const ObstacleEstimate e = tr.update(t, v_trolley * t, m);
      restarts += e.restarted;
      if (!e.present) continue;
      EXPECT_NEAR(e.position_m, person, 0.05 + 5.0 * sigma) << "t " << t;
      worst = std::max(worst, std::abs(e.velocity_mps));
      if (t >= reappear) {
        ++present_after;
        worst_after = std::max(worst_after, std::abs(e.velocity_mps));
      }
    }
    EXPECT_GE(restarts, 2) << "the gap is longer than coast_time_s: the track restarts";
    EXPECT_GT(present_after, 0);
    EXPECT_LT(worst, bound) << "a standing person seemed to walk (after the gap " << worst_after
                            << " m/s)";
  }
}

// The same filter still sees a person who really walks in, from the second
// scan at 1.6 m/s (ISO 13855's walking speed) with the sim scanner's noise,
// and every walker above 0.5 m/s within a few scans whatever the noise
// (from the scan where 5 sigma_v falls below half its speed: the second to
// the seventh for 1 to 10 mm of noise at 12-33 Hz).
TEST(ObstacleTracker, APersonWalkingInIsReadAsWalkingFromTheFirstScans) {
  {
    TrackerSettings s;
    s.range_noise_m = 0.003;
    ObstacleTracker tr{s};
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.003);
    constexpr double T = 0.04;
    for (int k = 0; k < 6; ++k) {
      const ObstacleEstimate e = tr.update(k * T, 0.0, at(4.0 - 1.6 * k * T + noise(rng), k * T));
      ASSERT_TRUE(e.present);
      if (k >= 1) {
        EXPECT_NEAR(e.velocity_mps, -1.6, 0.4) << "scan " << k + 1;
      }
    }
  }
  std::mt19937 rng(run_time_seed());
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(rng);
  };
  for (int trial = 0; trial < 40; ++trial) {
    TrackerSettings s;
    const double sigma = uniform(0.001, 0.01), T = uniform(0.03, 0.08);
    const double u = (rng() % 2 == 0 ? -1.0 : 1.0) * uniform(0.5, 1.6);
    s.range_noise_m = sigma;
    std::normal_distribution<double> noise(0.0, sigma);
    ObstacleTracker tr{s};
    // The scan from which 5 sigma_v is below half the walking speed.
    int first_sure = 2;
    while (s.velocity_significance * sigma *
               std::sqrt(12.0 * (first_sure - 1.0) / (first_sure * (first_sure + 1.0))) /
               ((first_sure - 1.0) * T) >
           0.5 * std::abs(u)) {
      ++first_sure;
    }
    SCOPED_TRACE("trial " + std::to_string(trial) + ": u " + std::to_string(u) + " sigma " +
                 std::to_string(sigma) + " T " + std::to_string(T) + " sure from scan " +
                 std::to_string(first_sure));
    EXPECT_LE(first_sure, 8) << "reported by the end of settling at the latest";
    for (int k = 0; k < 12; ++k) {
      const double t = k * T;
      const ObstacleEstimate e = tr.update(t, 0.0, at(5.0 + u * t + noise(rng), t));
      ASSERT_TRUE(e.present);
      if (k + 1 >= first_sure) {
        EXPECT_NEAR(e.velocity_mps, u, 0.5 * std::abs(u)) << "scan " << k + 1;
      }
    }
  }
}

// ------------------------------------------------------------ fusion
TEST(FuseMeasurements, TheNearestObjectWinsAndOfItTheNewestScan) {
  // Scanner A saw the person at 1.20 m (world) at 1.00 s; B at 1.21 m at 1.03 s.
  const ObstacleMeasurement a{true, 1.20, 1.00, 0.0}, b{true, 1.11, 1.03, 0.1};
  const ObstacleMeasurement both[] = {a, b};
  ObstacleMeasurement f = fuse_measurements(both, 2, 1.0, 0.05);
  EXPECT_EQ(f.stamp_s, 1.03) << "the same object: B's newer scan, so the tracker gets it";
  // A frozen scanner's old scan of a nearer point never masks B's newer one.
  const ObstacleMeasurement frozen{true, 1.18, 0.70, 0.0};
  const ObstacleMeasurement with_frozen[] = {frozen, b};
  EXPECT_EQ(fuse_measurements(with_frozen, 2, 1.0, 0.05).stamp_s, 1.03);
  // A farther object seen by a newer scan never replaces the nearer one.
  const ObstacleMeasurement wall{true, 3.0, 1.05, 0.0};
  const ObstacleMeasurement with_wall[] = {a, wall};
  f = fuse_measurements(with_wall, 2, 1.0, 0.05);
  EXPECT_EQ(f.stamp_s, 1.00);
  EXPECT_EQ(f.distance_m, 1.20);
  // Compared in the world frame at each stamp: a scan taken when the
  // trolley stood 0.5 m further on shows a smaller distance to an object
  // farther away (world 1.4 m): A's 1.2 m wins.
  const ObstacleMeasurement far_back{true, 0.9, 1.04, 0.5};  // world 1.4
  const ObstacleMeasurement moving[] = {a, far_back};
  EXPECT_EQ(fuse_measurements(moving, 2, 1.0, 0.05).stamp_s, 1.00);
  // Towards -x: distance counts along -x (world -x_trolley + d).
  const ObstacleMeasurement r1{true, 0.8, 2.0, 2.0}, r2{true, 0.5, 2.01, 2.0};
  const ObstacleMeasurement rear[] = {r1, r2};
  EXPECT_EQ(fuse_measurements(rear, 2, -1.0, 0.05).distance_m, 0.5);
  // Nothing present, or not finite: none.
  const ObstacleMeasurement nan{true, std::nan(""), 2.0, 0.0}, none{};
  const ObstacleMeasurement bad[] = {nan, none};
  EXPECT_FALSE(fuse_measurements(bad, 2, 1.0, 0.05).present);
  EXPECT_FALSE(fuse_measurements(bad, 0, 1.0, 0.05).present);
}

TEST(ObstacleTracker, AScanAMillisecondAfterTheLastCorrectsThePositionOnly) {
  TrackerSettings s;
  s.range_noise_m = 0.0;
  ObstacleTracker tr{s};
  ObstacleEstimate e;
  for (int k = 0; k < 20; ++k) e = tr.update(k * kT, 0.0, at(2.0, k * kT));
  ASSERT_NEAR(e.velocity_mps, 0.0, 1e-9);
  // Another scanner, 1 ms later, 4 mm nearer (its noise): no velocity from it.
  e = tr.update(19 * kT + 0.001, 0.0, at(1.996, 19 * kT + 0.001));
  EXPECT_NEAR(e.velocity_mps, 0.0, 1e-9);
  EXPECT_LT(e.position_m, 2.0);
  EXPECT_GT(e.position_m, 1.996);
}
