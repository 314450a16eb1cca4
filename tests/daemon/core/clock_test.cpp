#include "craned/daemon/clock.hpp"

#include <gtest/gtest.h>

namespace craned::daemon {
namespace {

TEST(SimulatedClock, SleepJumpsToTheDeadlineAndNeverBack) {
  SimulatedClock c(100);
  EXPECT_FALSE(c.is_real_time());
  c.sleep_until(500);
  EXPECT_EQ(c.now(), 500);
  c.sleep_until(200);  // already past: returns at once, time stays
  EXPECT_EQ(c.now(), 500);
  c.advance(7);
  EXPECT_EQ(c.now(), 507);
}

TEST(MonotonicClock, TimespecRoundTrip) {
  const TimeNs t = 12 * drivers::kNsPerSecond + 345'678'901;
  const timespec ts = to_timespec(t);
  EXPECT_EQ(ts.tv_sec, 12);
  EXPECT_EQ(ts.tv_nsec, 345'678'901);
  EXPECT_EQ(from_timespec(ts), t);
}

TEST(MonotonicClock, SleepUntilAPastDeadlineReturnsAndTimeIsMonotonic) {
  MonotonicClock c;
  EXPECT_TRUE(c.is_real_time());
  const TimeNs a = c.now();
  c.sleep_until(a - 1'000'000);  // in the past: must not block
  const TimeNs b = c.now();
  EXPECT_GE(b, a);
  c.sleep_until(b + 1000);  // 1 us ahead: returns at or after it
  EXPECT_GE(c.now(), b + 1000);
}

}  // namespace
}  // namespace craned::daemon
