// SimLidar: ray-casting from the trolley, occlusion, missing returns, range, timing.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "craned/drivers/sim/lidar.hpp"
#include "sim_helpers.hpp"

namespace craned::drivers::sim {
namespace {

using test::configure;
using test::kMs;
using test::make_world;

constexpr double kPi = std::numbers::pi;
// -90..+90 deg in 0.5 deg steps: 361 beams, beam 180 straight ahead.
constexpr const char* kFront =
    "angle_min_rad: -1.5707963267948966\nangle_max_rad: 1.5707963267948966\n"
    "angle_step_rad: 0.008726646259971648\n";
constexpr int kAhead = 180;

RangeScan scan_at(SimLidar& lidar, TimeNs t) {
  RangeScan s;
  EXPECT_TRUE(lidar.read(t, s));
  return s;
}

TEST(SimLidar, APersonAheadAppearsAtDistanceMinusRadius) {
  auto world = make_world("obstacles:\n  - {shape: circle, x_m: 1.2, y_m: 0.0, width_m: 0.4}");
  SimLidar lidar(world);
  configure(lidar, kFront);
  ASSERT_TRUE(lidar.activate(0).ok);
  const RangeScan s = scan_at(lidar, 0);
  EXPECT_EQ(s.count, 361);
  EXPECT_NEAR(s.angle_start_rad + kAhead * s.angle_step_rad, 0.0, 1e-6);
  EXPECT_NEAR(s.range_m[kAhead], 1.0, 1e-6);
  // The person spans asin(0.2 / 1.2) = 9.6 deg either side; beyond that, open space: no echo.
  EXPECT_TRUE(std::isfinite(s.range_m[kAhead + 18]));
  EXPECT_TRUE(std::isnan(s.range_m[kAhead + 21]));
  EXPECT_TRUE(std::isnan(s.range_m[0]));
}

TEST(SimLidar, TheNearerObjectHidesTheOneBehind) {
  auto world = make_world(R"(
obstacles:
  - {shape: circle, x_m: 1.2, y_m: 0.0, width_m: 0.4, disappear_s: 1.0}
  - {shape: circle, x_m: 2.0, y_m: 0.0, width_m: 0.4}
)");
  SimLidar lidar(world);
  configure(lidar, kFront);
  ASSERT_TRUE(lidar.activate(0).ok);
  EXPECT_NEAR(scan_at(lidar, 0).range_m[kAhead], 1.0, 1e-6);
  EXPECT_NEAR(scan_at(lidar, 1000 * kMs).range_m[kAhead], 1.8, 1e-6);  // the first one left
}

TEST(SimLidar, MountingPoseOnTheTrolley) {
  auto world = make_world(R"(
initial_state: {x_m: 0.5}
obstacles:
  - {shape: circle, x_m: 2.0, y_m: 0.0, width_m: 0.4}
  - {shape: circle, x_m: -1.0, y_m: 0.5, width_m: 0.4}
)");
  SimLidar ahead(world), behind(world);
  configure(ahead, kFront);
  ahead.set_mount({0.3, 0.0, 0.0});
  // Looking backwards from 0.5 m to the left: the second person is straight ahead of it.
  behind.set_mount({0.0, 0.5, 3.141592653589793});  // before configure(), which keeps it
  configure(behind, kFront);
  ASSERT_TRUE(ahead.activate(0).ok);
  ASSERT_TRUE(behind.activate(0).ok);
  EXPECT_NEAR(scan_at(ahead, 0).range_m[kAhead], 2.0 - 0.2 - 0.5 - 0.3, 1e-6);
  EXPECT_NEAR(scan_at(behind, 0).range_m[kAhead], 0.5 + 1.0 - 0.2, 1e-6);
}

TEST(SimLidar, FollowsTheTrolleyAndTheWalkingPerson) {
  auto world = make_world(R"(
initial_state: {v_mps: 0.2}
obstacles:
  - {shape: circle, x_m: 3.0, y_m: 0.0, width_m: 0.4, vx_mps: -0.5, appear_s: 1.0}
)");
  SimLidar lidar(world);
  configure(lidar, std::string(kFront) + "scan_period_s: 0.04");
  ASSERT_TRUE(lidar.activate(0).ok);
  world->start(0);
  EXPECT_TRUE(std::isnan(scan_at(lidar, 500 * kMs).range_m[kAhead]));  // not there yet
  // At 2 s: trolley at 0.4 m (free, no swing: constant speed), person at 2.5 m.
  EXPECT_NEAR(scan_at(lidar, 2000 * kMs).range_m[kAhead], 2.5 - 0.2 - 0.4, 1e-5);
}

TEST(SimLidar, ScanTimingLatencyAndSequence) {
  auto world = make_world(
      "initial_state: {v_mps: 0.1}\nobstacles:\n  - {shape: box, x_m: 5, y_m: 0, width_m: 4}");
  SimLidar lidar(world);
  configure(lidar, std::string(kFront) + "scan_period_s: 0.04\nlatency_s: 0.02");
  EXPECT_TRUE([&] {
    RangeScan s;
    return !lidar.read(0, s);
  }());  // not active: no scan
  ASSERT_TRUE(lidar.activate(0).ok);
  world->start(0);
  RangeScan s;
  EXPECT_FALSE(lidar.read(10 * kMs, s));  // the first scan is not out yet
  s = scan_at(lidar, 105 * kMs);          // scans at 0, 40, 80 ms; 80 + 20 <= 105
  EXPECT_EQ(s.header.stamp_ns, 80 * kMs);
  EXPECT_EQ(s.header.sequence, 3u);
  EXPECT_TRUE(s.header.valid);
  // The range is the one at the stamp, not at the read: trolley at 0.008 m.
  EXPECT_NEAR(s.range_m[kAhead], 5.0 - 2.0 - 0.008, 1e-5);
  EXPECT_EQ(scan_at(lidar, 119 * kMs).header.sequence, 3u);  // the same scan again
}

TEST(SimLidar, MissingReturnsAtTheConfiguredRate) {
  auto world = make_world("hall: {x_min_m: -5, x_max_m: 5, y_min_m: -5, y_max_m: 5}");
  SimLidar lidar(world);
  configure(lidar, std::string(kFront) + "dropout_probability: 0.3\nno_echo: zero");
  ASSERT_TRUE(lidar.activate(0).ok);
  int missing = 0, total = 0, nan = 0;
  for (int k = 0; k < 20; ++k) {
    const RangeScan s = scan_at(lidar, k * 40 * kMs);
    for (int i = 0; i < s.count; ++i) {
      ++total;
      missing += s.range_m[i] == 0.0f;
      nan += std::isnan(s.range_m[i]);
    }
  }
  EXPECT_NEAR(static_cast<double>(missing) / total, 0.3, 0.02);  // 7220 beams: sd 0.005
  EXPECT_EQ(nan, 0);                                             // no_echo: zero
}

TEST(SimLidar, NothingBeyondItsRange) {
  auto world = make_world(R"(
obstacles:
  - {shape: circle, x_m: 25.0, y_m: 0.0, width_m: 0.4}
  - {shape: circle, x_m: 0.0, y_m: 15.0, width_m: 0.4}
)");
  SimLidar lidar(world);
  configure(lidar, std::string(kFront) + "range_max_m: 20");
  ASSERT_TRUE(lidar.activate(0).ok);
  const RangeScan s = scan_at(lidar, 0);
  EXPECT_TRUE(std::isnan(s.range_m[kAhead]));  // 24.8 m away
  EXPECT_NEAR(s.range_m[360], 14.8, 1e-5);     // 15 m to the left: seen
  EXPECT_FLOAT_EQ(s.range_max_m, 20.0f);
}

TEST(SimLidar, RangeNoiseHasTheConfiguredSpread) {
  auto world =
      make_world("obstacles:\n  - {shape: box, x_m: 4, y_m: 0, width_m: 100, length_m: 2}");
  SimLidar lidar(world);
  configure(
      lidar,
      "range_noise_std_m: 0.01\nangle_min_rad: -0.5\nangle_max_rad: 0.5\nangle_step_rad: 0.0087");
  ASSERT_TRUE(lidar.activate(0).ok);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int k = 0; k < 50; ++k) {
    const RangeScan s = scan_at(lidar, k * 40 * kMs);
    for (int i = 0; i < s.count; ++i) {
      const double angle = s.angle_start_rad + i * s.angle_step_rad;
      const double e = static_cast<double>(s.range_m[i]) - 3.0 / std::cos(angle);
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  EXPECT_NEAR(sum / n, 0.0, 4 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.0005);
}

TEST(SimLidar, RejectsBadParametersNamingTheKey) {
  auto world = make_world("{}");
  SimLidar lidar(world);
  auto key_of = [&](const std::string& text) -> std::string {
    try {
      configure(lidar, text);
    } catch (const config::ConfigError& e) {
      return e.key_path();
    }
    return "(no error)";
  };
  EXPECT_EQ(key_of("angle_step_rad: 0.0001"), "angle_step_rad");  // too many beams
  EXPECT_EQ(key_of("angle_min_rad: 1\nangle_max_rad: 0.5"), "angle_max_rad");
  EXPECT_EQ(key_of("no_echo: inf"), "no_echo");
  EXPECT_EQ(key_of("dropout_probability: 1.0"), "dropout_probability");
  EXPECT_EQ(key_of("range_min_m: 5\nrange_max_m: 4"), "range_max_m");
  EXPECT_EQ(key_of("latency_s: 0.99"), "latency_s");
  EXPECT_EQ(key_of("yaw: 1"), "yaw");
  // The pose is the scanner's (drivers.range_scanners[i].mount), not a parameter.
  EXPECT_EQ(key_of("x_offset_m: 0.3"), "x_offset_m");
  EXPECT_EQ(key_of("yaw_rad: 0.0"), "yaw_rad");
  EXPECT_EQ(key_of("angle_min_rad: -3.14159\nangle_max_rad: 3.14159\nangle_step_rad: 0.004363323"),
            "(no error)");
}

}  // namespace
}  // namespace craned::drivers::sim
