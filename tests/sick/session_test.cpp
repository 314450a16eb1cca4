// Start-up handshake, reconnect back-off and stale detection, with the time
// passed in (no clock, no sleeping).
#include "craned/drivers/sick/session.hpp"

#include <gtest/gtest.h>

#include <string>
#include <thread>

#include "craned/drivers/sick/latest_buffer.hpp"

namespace craned::drivers::sick {
namespace {

constexpr TimeNs kMs = 1'000'000;
using Step = StartupSequence::Step;

StartupSequence::Timing timing() {
  StartupSequence::Timing t;
  t.reply_timeout_ns = 1000 * kMs;
  t.ready_poll_interval_ns = 500 * kMs;
  t.ready_timeout_ns = 3000 * kMs;
  return t;
}

std::string poll(StartupSequence& s, TimeNs now) {
  const auto r = s.poll(now);
  return r ? std::string(*r) : std::string("<none>");
}

TEST(SickStartup, HappyPathSendsTheSequenceInOrder) {
  StartupSequence s(timing());
  EXPECT_EQ(poll(s, 0), "<none>");  // not started
  s.start(0);
  EXPECT_EQ(poll(s, 0), "sMN SetAccessMode 03 F4724744");
  EXPECT_EQ(poll(s, 1), "<none>");  // each request once
  s.on_telegram("sAN SetAccessMode 1", 10 * kMs);
  EXPECT_EQ(s.step(), Step::kStartMeasurement);
  EXPECT_EQ(poll(s, 10 * kMs), "sMN LMCstartmeas");
  s.on_telegram("sAN LMCstartmeas 0", 20 * kMs);
  EXPECT_EQ(poll(s, 20 * kMs), "sRN STlms");
  s.on_telegram("sRA STlms 7 0 8 16:44:35 8 17.03.2013 0 0 0", 30 * kMs);
  EXPECT_EQ(poll(s, 30 * kMs), "sMN Run");
  s.on_telegram("sAN Run 1", 40 * kMs);
  EXPECT_EQ(poll(s, 40 * kMs), "sEN LMDscandata 1");
  EXPECT_FALSE(s.done());
  s.on_telegram("sEA LMDscandata 1", 50 * kMs);
  EXPECT_TRUE(s.done());
  EXPECT_FALSE(s.failed());
  EXPECT_EQ(poll(s, 60 * kMs), "<none>");
  EXPECT_EQ(s.ready_polls(), 1);
}

/// Drives the sequence up to the STlms poll.
void to_wait_ready(StartupSequence& s, TimeNs now) {
  s.start(now);
  ASSERT_EQ(poll(s, now), "sMN SetAccessMode 03 F4724744");
  s.on_telegram("sAN SetAccessMode 1", now);
  ASSERT_EQ(poll(s, now), "sMN LMCstartmeas");
  s.on_telegram("sAN LMCstartmeas 0", now);
  ASSERT_EQ(poll(s, now), "sRN STlms");
}

TEST(SickStartup, NotReadyIsPolledAgainAfterTheInterval) {
  StartupSequence s(timing());
  to_wait_ready(s, 0);
  s.on_telegram("sRA STlms 3 0 8 00:00:00", 10 * kMs);  // 3 = starting up
  EXPECT_EQ(s.step(), Step::kWaitReady);
  EXPECT_EQ(poll(s, 100 * kMs), "<none>");
  EXPECT_EQ(poll(s, 509 * kMs), "<none>");
  EXPECT_EQ(poll(s, 510 * kMs), "sRN STlms");
  s.on_telegram("sRA STlms 7 0", 520 * kMs);
  EXPECT_EQ(s.step(), Step::kRun);
  EXPECT_EQ(s.ready_polls(), 2);
}

TEST(SickStartup, NeverReadyFails) {
  StartupSequence s(timing());
  to_wait_ready(s, 0);
  s.on_telegram("sRA STlms 3", 0);
  TimeNs now = 0;
  while (!s.failed() && now < 10'000 * kMs) {
    now += 100 * kMs;
    if (poll(s, now) == "sRN STlms") s.on_telegram("sRA STlms 3", now);
  }
  ASSERT_TRUE(s.failed());
  EXPECT_GT(now, 3000 * kMs);  // not before the ready timeout
  EXPECT_LE(now, 3100 * kMs);
  EXPECT_NE(std::string(s.failure()).find("ready"), std::string::npos);
}

TEST(SickStartup, MissingReplyTimesOut) {
  StartupSequence s(timing());
  s.start(0);
  ASSERT_EQ(poll(s, 0), "sMN SetAccessMode 03 F4724744");
  EXPECT_EQ(poll(s, 1000 * kMs), "<none>");
  EXPECT_FALSE(s.failed());
  EXPECT_EQ(poll(s, 1001 * kMs), "<none>");
  ASSERT_TRUE(s.failed());
  EXPECT_STREQ(s.failure(), "no reply to SetAccessMode");
}

TEST(SickStartup, ErrorReplyFailsWithItsCode) {
  StartupSequence s(timing());
  to_wait_ready(s, 0);
  s.on_telegram("sFA 5", 0);
  ASSERT_TRUE(s.failed());
  EXPECT_EQ(s.device_error(), 5u);
}

TEST(SickStartup, RefusedAccessFails) {
  StartupSequence s(timing());
  s.start(0);
  poll(s, 0);
  s.on_telegram("sAN SetAccessMode 0", 0);
  EXPECT_TRUE(s.failed());
  EXPECT_FALSE(s.device_error());
}

TEST(SickStartup, RefusedScanStreamFails) {
  StartupSequence s(timing());
  to_wait_ready(s, 0);
  s.on_telegram("sRA STlms 7", 0);
  poll(s, 0);
  s.on_telegram("sAN Run 1", 0);
  poll(s, 0);
  s.on_telegram("sEA LMDscandata 0", 0);
  EXPECT_TRUE(s.failed());
}

TEST(SickStartup, UnrelatedTelegramsAreIgnored) {
  StartupSequence s(timing());
  s.start(0);
  poll(s, 0);
  s.on_telegram("sSN LMDscandata 1 1 89A27F 0 0", 0);  // still streaming from before
  s.on_telegram("sAN LMCstartmeas 0", 0);              // not what we asked
  s.on_telegram("garbage", 0);
  EXPECT_EQ(s.step(), Step::kSetAccessMode);
  EXPECT_EQ(s.ignored_telegrams(), 3u);
  s.on_telegram("sAN SetAccessMode 1", 0);
  EXPECT_EQ(s.step(), Step::kStartMeasurement);
}

TEST(SickStartup, RestartBeginsAgain) {
  StartupSequence s(timing());
  s.start(0);
  poll(s, 0);
  s.on_telegram("sFA 1", 0);
  ASSERT_TRUE(s.failed());
  s.start(5000 * kMs);
  EXPECT_FALSE(s.failed());
  EXPECT_STREQ(s.failure(), "");
  EXPECT_EQ(poll(s, 5000 * kMs), "sMN SetAccessMode 03 F4724744");
}

TEST(SickBackoff, DoublesUpToTheMaximumAndResetsOnSuccess) {
  ReconnectBackoff b(500 * kMs, 4000 * kMs);
  EXPECT_EQ(b.on_failure(0), 500 * kMs);
  EXPECT_EQ(b.on_failure(1000 * kMs), 2000 * kMs);
  EXPECT_EQ(b.on_failure(0), 2000 * kMs);
  EXPECT_EQ(b.on_failure(0), 4000 * kMs);
  EXPECT_EQ(b.on_failure(0), 4000 * kMs);
  EXPECT_EQ(b.failures_in_a_row(), 5);
  b.on_success();
  EXPECT_EQ(b.failures_in_a_row(), 0);
  EXPECT_EQ(b.on_failure(7 * kMs), 507 * kMs);
}

TEST(SickBackoff, MaximumThatIsNotAPowerOfTwoOfTheMinimum) {
  ReconnectBackoff b(300 * kMs, 1000 * kMs);
  EXPECT_EQ(b.on_failure(0), 300 * kMs);
  EXPECT_EQ(b.on_failure(0), 600 * kMs);
  EXPECT_EQ(b.on_failure(0), 1000 * kMs);
  EXPECT_EQ(b.on_failure(0), 1000 * kMs);
}

TEST(SickStale, StaleUntilTheFirstSampleThenAfterTheTimeout) {
  StaleMonitor m(100 * kMs);
  EXPECT_TRUE(m.update(0));
  EXPECT_EQ(m.stale_events(), 0u);  // never fresh: no event
  m.on_new_sample(1000 * kMs);
  EXPECT_FALSE(m.update(1000 * kMs));
  EXPECT_FALSE(m.update(1100 * kMs));  // exactly at the limit: still fresh
  EXPECT_TRUE(m.update(1100 * kMs + 1));
  EXPECT_EQ(m.stale_events(), 1u);
  EXPECT_TRUE(m.update(1500 * kMs));
  EXPECT_EQ(m.stale_events(), 1u);  // one event per outage
  m.on_new_sample(1600 * kMs);
  EXPECT_FALSE(m.update(1650 * kMs));
  EXPECT_TRUE(m.update(1800 * kMs));
  EXPECT_EQ(m.stale_events(), 2u);
}

TEST(SickLatestBuffer, ConsumerGetsTheNewestValueOnce) {
  LatestBuffer<int> b;
  EXPECT_FALSE(b.consume());
  b.write_slot() = 1;
  b.publish();
  b.write_slot() = 2;
  b.publish();
  ASSERT_TRUE(b.consume());
  EXPECT_EQ(b.read_slot(), 2);
  EXPECT_FALSE(b.consume());
  EXPECT_EQ(b.read_slot(), 2);
  b.write_slot() = 3;
  b.publish();
  ASSERT_TRUE(b.consume());
  EXPECT_EQ(b.read_slot(), 3);
}

TEST(SickLatestBuffer, NoTornValuesAcrossThreads) {
  struct Value {
    std::uint64_t a[64];
  };
  LatestBuffer<Value> b;
  constexpr std::uint64_t kCount = 200'000;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kCount; ++i) {
      Value& v = b.write_slot();
      for (auto& x : v.a) x = i;
      b.publish();
    }
  });
  std::uint64_t last = 0, torn = 0, backwards = 0;
  while (last < kCount) {
    if (!b.consume()) continue;
    const Value& v = b.read_slot();
    for (const auto x : v.a) torn += x != v.a[0];
    backwards += v.a[0] < last;
    last = v.a[0];
  }
  producer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(last, kCount);
}

}  // namespace
}  // namespace craned::drivers::sick
