// WatchdogGate: WATCHDOG=1 only while the loop's cycle counter advances,
// and not more often than a quarter of the timeout. Time is passed in.
#include "craned/service/watchdog_gate.hpp"

#include <gtest/gtest.h>

namespace craned::service {
namespace {

using namespace std::chrono_literals;
constexpr std::int64_t kMs = 1'000'000;

TEST(WatchdogGate, PingPeriodIsAQuarterOfTheTimeout) {
  WatchdogGate gate(2s, 0);
  EXPECT_EQ(gate.ping_period(), 500ms);
}

TEST(WatchdogGate, NoPingBeforeTheLoopHasRun) {
  WatchdogGate gate(2s, 0);
  for (std::int64_t t = 0; t < 10'000 * kMs; t += 100 * kMs) EXPECT_FALSE(gate.should_ping(0, t));
}

TEST(WatchdogGate, PingsAtOnceWhenTheLoopFirstAdvances) {
  WatchdogGate gate(2s, 5);
  EXPECT_FALSE(gate.should_ping(5, 0));
  EXPECT_TRUE(gate.should_ping(6, 10 * kMs));
}

TEST(WatchdogGate, AHealthyLoopIsPingedEveryQuarterTimeout) {
  WatchdogGate gate(2s, 0);
  int pings = 0;
  std::int64_t last_ping = -1;
  // Checked every 100 ms for 10 s; the loop advances 2 cycles per check (20 Hz).
  for (std::int64_t i = 1; i <= 100; ++i) {
    const std::int64_t t = i * 100 * kMs;
    if (gate.should_ping(static_cast<std::uint64_t>(2 * i), t)) {
      if (last_ping >= 0) {
        EXPECT_GE(t - last_ping, 500 * kMs);
      }
      last_ping = t;
      ++pings;
    }
  }
  EXPECT_EQ(pings, 20);  // 10 s / 500 ms
}

TEST(WatchdogGate, AStalledLoopStopsThePings) {
  WatchdogGate gate(2s, 0);
  ASSERT_TRUE(gate.should_ping(1, 0));
  // The loop advances once more, then stalls at cycle 2.
  EXPECT_FALSE(gate.should_ping(2, 100 * kMs));  // not due yet
  EXPECT_TRUE(gate.should_ping(2, 500 * kMs));   // due, and it did advance since the last ping
  for (std::int64_t t = 600 * kMs; t < 60'000 * kMs; t += 100 * kMs) {
    EXPECT_FALSE(gate.should_ping(2, t)) << "t = " << t / kMs << " ms";
  }
  // When the loop runs again, the pings resume.
  EXPECT_TRUE(gate.should_ping(3, 60'000 * kMs));
}

TEST(WatchdogGate, RejectsANonPositiveTimeout) {
  EXPECT_THROW(WatchdogGate(0s, 0), std::invalid_argument);
  EXPECT_THROW(WatchdogGate(-1s, 0), std::invalid_argument);
}

}  // namespace
}  // namespace craned::service
