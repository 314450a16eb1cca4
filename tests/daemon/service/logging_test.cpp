// Where craned logs: console on a terminal, the journal under systemd,
// never both into the journal.
#include "craned/service/logging.hpp"

#include <gtest/gtest.h>

#include <cstdlib>

#include "craned/service/notify.hpp"

namespace craned::service {
namespace {

TEST(LogTargets, ConsoleOnlyOutsideSystemd) {
  const LogTargets t = choose_log_targets(nullptr, nullptr, "64769:1234");
  EXPECT_TRUE(t.console);
  EXPECT_FALSE(t.journal);
}

TEST(LogTargets, JournalOnlyWhenStderrIsTheJournalStream) {
  const LogTargets t = choose_log_targets("0123abcd", "64769:1234", "64769:1234");
  EXPECT_FALSE(t.console);
  EXPECT_TRUE(t.journal);
}

TEST(LogTargets, BothWhenRunBySystemdButStderrIsElsewhere) {
  // e.g. StandardError=tty, or stderr redirected by hand.
  EXPECT_TRUE(choose_log_targets("0123abcd", nullptr, "64769:1234").console);
  EXPECT_TRUE(choose_log_targets("0123abcd", nullptr, "64769:1234").journal);
  EXPECT_TRUE(choose_log_targets(nullptr, "64769:1234", "1:2").console);
  EXPECT_TRUE(choose_log_targets(nullptr, "64769:1234", "1:2").journal);
}

TEST(LogTargets, EmptyVariablesCountAsUnset) {
  const LogTargets t = choose_log_targets("", "", "");
  EXPECT_TRUE(t.console);
  EXPECT_FALSE(t.journal);
}

TEST(Notify, IsANoOpOutsideSystemd) {
  // ctest does not run us under a notify socket.
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  EXPECT_EQ(notify_ready(), NotifyResult::kNotSupervised);
  EXPECT_EQ(notify_status("running"), NotifyResult::kNotSupervised);
  EXPECT_EQ(notify_watchdog(), NotifyResult::kNotSupervised);
  EXPECT_EQ(notify_stopping(), NotifyResult::kNotSupervised);
  EXPECT_FALSE(watchdog_timeout().has_value());
}

TEST(Notify, ReadsTheWatchdogTimeout) {
  setenv("WATCHDOG_USEC", "2000000", 1);
  unsetenv("WATCHDOG_PID");
  const auto timeout = watchdog_timeout();
  ASSERT_TRUE(timeout.has_value());
  EXPECT_EQ(timeout->count(), 2'000'000);
  unsetenv("WATCHDOG_USEC");
}

}  // namespace
}  // namespace craned::service
