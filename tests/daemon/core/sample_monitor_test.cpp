#include "craned/daemon/sample_monitor.hpp"

#include <gtest/gtest.h>

namespace craned::daemon {
namespace {

using drivers::SampleHeader;

constexpr TimeNs kMs = 1'000'000;

SampleHeader sample(std::uint32_t seq, TimeNs stamp, bool valid = true) {
  SampleHeader h;
  h.sequence = seq;
  h.stamp_ns = stamp;
  h.valid = valid;
  return h;
}

FreshnessMonitor monitor() {
  return FreshnessMonitor({30 * kMs, 3});
}

TEST(FreshnessMonitor, NewValidRecentSamplesAreFresh) {
  auto m = monitor();
  for (std::uint32_t i = 1; i <= 5; ++i) {
    EXPECT_EQ(m.check(true, sample(i, i * 50 * kMs), i * 50 * kMs + kMs), SampleStatus::kFresh);
  }
  EXPECT_EQ(m.stale_cycles(), 0);
  EXPECT_FALSE(m.tripped());
  EXPECT_EQ(m.stale_total(), 0u);
}

TEST(FreshnessMonitor, RepeatedSequenceIsStaleAndTripsAfterTheLimit) {
  auto m = monitor();
  EXPECT_EQ(m.check(true, sample(1, 0), kMs), SampleStatus::kFresh);
  EXPECT_EQ(m.check(true, sample(1, 0), 2 * kMs), SampleStatus::kRepeated);
  EXPECT_EQ(m.check(true, sample(1, 0), 3 * kMs), SampleStatus::kRepeated);
  EXPECT_FALSE(m.tripped());
  EXPECT_EQ(m.check(true, sample(1, 0), 4 * kMs), SampleStatus::kRepeated);
  EXPECT_TRUE(m.tripped());
  EXPECT_EQ(m.check(true, sample(2, 4 * kMs), 5 * kMs), SampleStatus::kFresh);
  EXPECT_FALSE(m.tripped());
  EXPECT_EQ(m.stale_total(), 3u);
}

TEST(FreshnessMonitor, OlderSequenceIsRepeated) {
  auto m = monitor();
  m.check(true, sample(10, 0), kMs);
  EXPECT_EQ(m.check(true, sample(9, kMs), 2 * kMs), SampleStatus::kRepeated);
}

TEST(FreshnessMonitor, SequenceWrapIsNew) {
  auto m = monitor();
  m.check(true, sample(0xFFFFFFFFu, 0), kMs);
  EXPECT_EQ(m.check(true, sample(0, kMs), 2 * kMs), SampleStatus::kFresh);
}

TEST(FreshnessMonitor, LateInvalidFutureAndMissingAreStale) {
  auto m = FreshnessMonitor({30 * kMs, 10});
  EXPECT_EQ(m.check(true, sample(1, 0), 31 * kMs), SampleStatus::kLate);
  EXPECT_EQ(m.check(true, sample(2, 40 * kMs, false), 41 * kMs), SampleStatus::kInvalid);
  EXPECT_EQ(m.check(true, sample(3, 60 * kMs), 59 * kMs), SampleStatus::kFuture);
  EXPECT_EQ(m.check(false, sample(4, 0), 70 * kMs), SampleStatus::kMissing);
  EXPECT_EQ(m.miss(), SampleStatus::kMissing);
  EXPECT_EQ(m.stale_cycles(), 5);
  EXPECT_EQ(m.last_status(), SampleStatus::kMissing);
}

TEST(FreshnessMonitor, NeverAnsweringSensorTrips) {
  auto m = monitor();
  for (int i = 0; i < 3; ++i) m.check(false, {}, i * kMs);
  EXPECT_TRUE(m.tripped());
}

TEST(FreshnessMonitor, SkippedSequenceNumbersCountAsLost) {
  auto m = monitor();
  m.check(true, sample(1, 0), kMs);
  EXPECT_EQ(m.check(true, sample(4, kMs), 2 * kMs), SampleStatus::kFresh);
  EXPECT_EQ(m.lost_total(), 2u);
}

}  // namespace
}  // namespace craned::daemon
