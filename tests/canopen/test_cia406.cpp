// CiA 406 scaling (steps, zero offset, direction, wrap) and plausibility.
#include <gtest/gtest.h>

#include <numbers>

#include "craned/drivers/canopen/cia406.hpp"

namespace craned::drivers::canopen {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr TimeNs kMs = 1'000'000;

EncoderScaling scaling(std::uint32_t zero = 1000, int direction = 1) {
  EncoderScaling s;
  s.steps_per_rev = 4096;
  s.total_range = 4096;
  s.zero_offset_counts = zero;
  s.direction = direction;
  return s;
}

TEST(Cia406, CountsToRadians) {
  const EncoderScaling s = scaling();
  EXPECT_DOUBLE_EQ(s.angle_rad(1000), 0.0);
  EXPECT_NEAR(s.angle_rad(1001), 2 * kPi / 4096, 1e-15);
  EXPECT_NEAR(s.angle_rad(1000 + 1024), kPi / 2, 1e-12);
  EXPECT_NEAR(s.angle_rad(999), -2 * kPi / 4096, 1e-15);
}

TEST(Cia406, WrapsAroundTheZeroOffset) {
  const EncoderScaling s = scaling(0);
  // Counts just below the wrap are small negative angles, not almost 2 pi.
  EXPECT_NEAR(s.angle_rad(4095), -2 * kPi / 4096, 1e-15);
  EXPECT_NEAR(s.angle_rad(4096 + 5), 5 * 2 * kPi / 4096, 1e-15) << "values above total_range wrap";
  EXPECT_NEAR(s.angle_rad(2048), -kPi, 1e-12) << "half a range maps to -pi";
}

TEST(Cia406, Direction) {
  const EncoderScaling s = scaling(1000, -1);
  EXPECT_NEAR(s.angle_rad(1010), -10 * 2 * kPi / 4096, 1e-15);
}

TEST(Cia406, MultiTurnRangeAndSignedValues) {
  EncoderScaling s = scaling(0);
  s.total_range = 4096 * 16;
  EXPECT_NEAR(s.angle_rad(4096 * 2), 4 * kPi, 1e-12);
  EXPECT_NEAR(s.angle_rad(-4096), -2 * kPi, 1e-12) << "an I32 position value";
}

TEST(Cia406, CountsInvertsAngle) {
  for (int dir : {1, -1}) {
    const EncoderScaling s = scaling(4000, dir);
    for (double th : {0.0, 0.01, -0.02, 0.5, -1.0}) {
      EXPECT_NEAR(s.angle_rad(s.counts(th)), th, 2 * kPi / 4096) << th << " dir " << dir;
    }
  }
}

TEST(Cia406, PlausibilityRejectsJumps) {
  RatePlausibility p(5.0, 0.0);
  EXPECT_TRUE(p.check(0, 0.0));
  EXPECT_TRUE(p.check(10 * kMs, 0.04));  // 4 rad/s
  EXPECT_FALSE(p.check(20 * kMs, 0.2));  // 16 rad/s: implausible
  EXPECT_FALSE(p.check(30 * kMs, 0.05)) << "jumping back is a jump too";
  EXPECT_TRUE(p.check(40 * kMs, 0.06));
}

TEST(Cia406, PlausibilityToleranceAndTime) {
  RatePlausibility p(5.0, 0.003);
  EXPECT_TRUE(p.check(0, 0.0));
  EXPECT_TRUE(p.check(0, 0.002)) << "same stamp, within the tolerance";
  EXPECT_FALSE(p.check(0, 0.01)) << "same stamp, beyond it";
  EXPECT_FALSE(p.check(10 * kMs, std::numeric_limits<double>::quiet_NaN()));
  p.reset();
  EXPECT_TRUE(p.check(50 * kMs, 1.0))
      << "the first sample after a reset has nothing to compare with";
}

}  // namespace
}  // namespace craned::drivers::canopen
