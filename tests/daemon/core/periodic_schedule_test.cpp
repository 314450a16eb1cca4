#include "craned/daemon/periodic_schedule.hpp"

#include <gtest/gtest.h>

#include "craned/daemon/clock.hpp"

namespace craned::daemon {
namespace {

constexpr TimeNs kPeriod = 50'000'000;  // 20 Hz

TEST(PeriodicSchedule, OnTimeCyclesAdvanceByOnePeriod) {
  PeriodicSchedule s(kPeriod, 1'000);
  for (int i = 0; i < 5; ++i) {
    const TimeNs release = s.deadline();
    EXPECT_FALSE(s.finish_cycle(release + 10'000'000));
    EXPECT_EQ(s.deadline(), release + kPeriod);
  }
  EXPECT_EQ(s.overruns(), 0u);
  EXPECT_EQ(s.consecutive_overruns(), 0);
}

TEST(PeriodicSchedule, FinishingExactlyAtTheNextReleaseIsNotAnOverrun) {
  PeriodicSchedule s(kPeriod, 0);
  EXPECT_FALSE(s.finish_cycle(kPeriod));
  EXPECT_EQ(s.overruns(), 0u);
}

TEST(PeriodicSchedule, OverrunIsCountedAndResyncedOntoTheGridWithoutBurst) {
  PeriodicSchedule s(kPeriod, 0);
  // The cycle released at 0 ends at 2.5 periods: releases at 1 and 2 periods
  // are missed; the next one is at 3 periods, not at 1 (no catch-up burst).
  EXPECT_TRUE(s.finish_cycle(2 * kPeriod + kPeriod / 2));
  EXPECT_EQ(s.deadline(), 3 * kPeriod);
  EXPECT_EQ(s.overruns(), 1u);
  EXPECT_EQ(s.skipped_releases(), 2u);
  EXPECT_EQ(s.consecutive_overruns(), 1);
}

TEST(PeriodicSchedule, ConsecutiveOverrunsResetAfterACycleOnTime) {
  PeriodicSchedule s(kPeriod, 0);
  EXPECT_TRUE(s.finish_cycle(s.deadline() + kPeriod + 1));
  EXPECT_TRUE(s.finish_cycle(s.deadline() + kPeriod + 1));
  EXPECT_EQ(s.consecutive_overruns(), 2);
  EXPECT_FALSE(s.finish_cycle(s.deadline() + 1));
  EXPECT_EQ(s.consecutive_overruns(), 0);
  EXPECT_EQ(s.overruns(), 2u);
}

TEST(PeriodicSchedule, DrivenBySimulatedClockWithSlowCycles) {
  SimulatedClock clock(0);
  PeriodicSchedule s(kPeriod, 0);
  int overruns = 0;
  for (int i = 0; i < 10; ++i) {
    clock.sleep_until(s.deadline());
    EXPECT_EQ(clock.now() % kPeriod, 0);                 // always released on the grid
    clock.advance(i == 4 ? kPeriod + 1 : kPeriod / 10);  // cycle 4 is too slow
    if (s.finish_cycle(clock.now())) ++overruns;
  }
  EXPECT_EQ(overruns, 1);
  EXPECT_EQ(s.overruns(), 1u);
}

}  // namespace
}  // namespace craned::daemon
