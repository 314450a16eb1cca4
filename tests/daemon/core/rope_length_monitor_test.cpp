// RopeLengthMonitor: the rope length stream's staleness, plausibility (NaN,
// range, rate against the hoist's speed limit between stamps) and coverage by
// the learned model.
#include "craned/daemon/rope_length_monitor.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace craned::daemon {
namespace {

constexpr TimeNs kMs = 1'000'000;

RopeLengthLimits limits() {
  RopeLengthLimits l;
  l.min_length_m = 1.5;
  l.max_length_m = 1.7;
  l.speed_max_mps = 0.5;
  l.margin_m = 0.01;
  l.model_length_m = 1.6;
  l.covered_tolerance_m = 0.1;
  return l;
}

drivers::RopeLengthSample sample(std::uint32_t seq, TimeNs stamp, double length) {
  drivers::RopeLengthSample s;
  s.header.sequence = seq;
  s.header.stamp_ns = stamp;
  s.header.valid = true;
  s.length_m = length;
  return s;
}

TEST(RopeLengthMonitor, JudgesRangeRateAndCoverage) {
  RopeLengthMonitor m(limits(), FreshnessLimits{60 * kMs, 3});
  EXPECT_EQ(m.length_m(), 1.6);  // the model's length before any sample
  auto v = m.check(sample(1, 0, 1.6), 0);
  EXPECT_TRUE(v.fresh);
  EXPECT_FALSE(v.outside_model);
  // 50 ms later: up to 0.5 * 0.05 + 0.01 = 0.035 m is plausible.
  v = m.check(sample(2, 50 * kMs, 1.634), 50 * kMs);
  EXPECT_TRUE(v.fresh);
  v = m.check(sample(3, 100 * kMs, 1.634 + 0.036), 100 * kMs);
  EXPECT_TRUE(v.implausible);
  EXPECT_FALSE(v.fresh);
  EXPECT_EQ(m.length_m(), 1.634);  // the last plausible one is kept
  // The rate is against the last plausible sample's stamp: 100 ms later, 0.06 m.
  v = m.check(sample(4, 150 * kMs, 1.634 + 0.059), 150 * kMs);
  EXPECT_TRUE(v.fresh);
  EXPECT_FALSE(v.outside_model);  // 0.093 m from the model: within 0.1
  v = m.check(sample(5, 200 * kMs, 1.702), 200 * kMs);
  EXPECT_TRUE(v.fresh);  // within the range + margin
  EXPECT_TRUE(v.outside_model);
  v = m.check(sample(6, 250 * kMs, 1.711), 250 * kMs);
  EXPECT_TRUE(v.implausible);  // beyond the range + margin
  v = m.check(sample(7, 300 * kMs, std::numeric_limits<double>::quiet_NaN()), 300 * kMs);
  EXPECT_TRUE(v.implausible);
  v = m.check(sample(8, 350 * kMs, std::numeric_limits<double>::infinity()), 350 * kMs);
  EXPECT_TRUE(v.implausible);
  EXPECT_TRUE(m.tripped());  // implausible samples are stale: three in a row
}

TEST(RopeLengthMonitor, StaleRepeatedAndInvalidSamplesTrip) {
  RopeLengthMonitor m(limits(), FreshnessLimits{60 * kMs, 3});
  ASSERT_TRUE(m.check(sample(1, 0, 1.6), 0).fresh);
  EXPECT_EQ(m.check(sample(1, 0, 1.6), 50 * kMs).status, SampleStatus::kRepeated);
  auto invalid = sample(2, 100 * kMs, 1.6);
  invalid.header.valid = false;
  const auto v = m.check(invalid, 100 * kMs);
  EXPECT_EQ(v.status, SampleStatus::kInvalid);
  EXPECT_FALSE(v.implausible);  // the source said invalid: stale, not implausible
  EXPECT_FALSE(m.tripped());
  EXPECT_EQ(m.check(sample(3, 50 * kMs, 1.6), 150 * kMs).status, SampleStatus::kLate);
  EXPECT_TRUE(m.tripped());
  EXPECT_TRUE(m.check(sample(4, 200 * kMs, 1.6), 200 * kMs).fresh);
  EXPECT_FALSE(m.tripped());
}

}  // namespace
}  // namespace craned::daemon
