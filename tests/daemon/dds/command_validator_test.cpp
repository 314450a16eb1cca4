// Every rule of CommandValidator, with the time passed in (no clock, no DDS).
#include "craned/dds/command_validator.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace craned::dds {
namespace {

using ::testing::HasSubstr;

constexpr std::uint64_t kSecond = 1'000'000'000ULL;
constexpr std::uint8_t kGoto = 0, kStop = 1, kResume = 2, kEstop = 3, kReset = 4;

CommandPolicy policy() {
  CommandPolicy p;
  p.x_min_m = 0.0;
  p.x_max_m = 10.0;
  p.max_per_second = 3;
  return p;
}

CommandInput cmd(std::uint32_t sequence, std::uint8_t kind, double target_m = 0.0,
                 std::string_view sender = "op") {
  CommandInput c;
  c.sender = sender;
  c.sequence = sequence;
  c.kind = kind;
  c.target_m = target_m;
  return c;
}

TEST(CommandValidator, AcceptsAGotoInsideTheLimitsAndFillsTheRecord) {
  CommandValidator v(policy());
  const Verdict r = v.check(cmd(7, kGoto, 4.5), 100);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_EQ(r.reason, "GOTO target_m = 4.5 m");
  EXPECT_EQ(r.record.kind, CommandKind::kGoto);
  EXPECT_EQ(r.record.sequence, 7u);
  EXPECT_DOUBLE_EQ(r.record.target_m, 4.5);
  EXPECT_STREQ(r.record.sender, "op");
  EXPECT_EQ(r.record.received_ns, 100u);
}

TEST(CommandValidator, AcceptsEveryKnownKind) {
  CommandValidator v(policy());
  std::uint32_t seq = 1;
  std::uint64_t t = kSecond;
  for (std::uint8_t kind : {kGoto, kStop, kResume, kEstop, kReset}) {
    t += kSecond;  // stay clear of the rate limit
    const Verdict r = v.check(cmd(seq++, kind, 1.0), t);
    EXPECT_TRUE(r.accepted) << int(kind) << ": " << r.reason;
    EXPECT_EQ(static_cast<std::uint8_t>(r.record.kind), kind);
  }
}

TEST(CommandValidator, RejectsAnUnknownKindNamingTheValue) {
  CommandValidator v(policy());
  const Verdict r = v.check(cmd(1, 9), kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("kind = 9: unknown"));
}

TEST(CommandValidator, RejectsANonFiniteTarget) {
  CommandValidator v(policy());
  const Verdict nan = v.check(cmd(1, kGoto, std::nan("")), kSecond);
  EXPECT_FALSE(nan.accepted);
  EXPECT_THAT(nan.reason, HasSubstr("target_m = nan: not a finite number"));
  const Verdict inf = v.check(cmd(2, kGoto, std::numeric_limits<double>::infinity()), kSecond);
  EXPECT_FALSE(inf.accepted);
  EXPECT_THAT(inf.reason, HasSubstr("target_m = inf"));
}

TEST(CommandValidator, RejectsATargetOutsideTheTravelLimits) {
  CommandValidator v(policy());
  const Verdict high = v.check(cmd(1, kGoto, 12.5), kSecond);
  EXPECT_FALSE(high.accepted);
  EXPECT_EQ(high.reason, "target_m = 12.5: outside the travel limits [0, 10] m");
  const Verdict low = v.check(cmd(2, kGoto, -0.01), kSecond);
  EXPECT_FALSE(low.accepted);
  EXPECT_THAT(low.reason, HasSubstr("target_m = -0.01"));
}

TEST(CommandValidator, AcceptsTargetsOnTheLimits) {
  CommandValidator v(policy());
  EXPECT_TRUE(v.check(cmd(1, kGoto, 0.0), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(2, kGoto, 10.0), kSecond).accepted);
}

TEST(CommandValidator, IgnoresTheTargetOfOtherKinds) {
  CommandValidator v(policy());
  const Verdict r = v.check(cmd(1, kStop, std::nan("")), kSecond);
  EXPECT_TRUE(r.accepted) << r.reason;
  EXPECT_EQ(r.record.target_m, 0.0);
}

TEST(CommandValidator, RejectsARepeatedSequence) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(5, kStop), kSecond).accepted);
  const Verdict r = v.check(cmd(5, kStop), 2 * kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "sequence = 5 from \"op\": not newer than 5 (repeated or out of order)");
}

TEST(CommandValidator, RejectsAnOlderSequence) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(10, kStop), kSecond).accepted);
  const Verdict r = v.check(cmd(9, kStop), 2 * kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("sequence = 9"));
}

TEST(CommandValidator, AcceptsAGapInTheSequence) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(10, kStop), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(1000, kStop), 2 * kSecond).accepted);
}

TEST(CommandValidator, SequenceMayWrapAround) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(0xFFFFFFFEu, kStop), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(3, kStop), 2 * kSecond).accepted);  // 3 is newer after the wrap
  EXPECT_FALSE(v.check(cmd(0xFFFFFFFFu, kStop), 3 * kSecond).accepted);  // now old
}

TEST(CommandValidator, SequencesAreCountedPerSender) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(5, kStop, 0.0, "a"), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(5, kStop, 0.0, "b"), kSecond).accepted);
  EXPECT_FALSE(v.check(cmd(5, kStop, 0.0, "a"), kSecond).accepted);
}

TEST(CommandValidator, ARejectedCommandStillUsesUpItsSequence) {
  CommandValidator v(policy());
  ASSERT_FALSE(v.check(cmd(5, kGoto, 99.0), kSecond).accepted);  // out of limits
  const Verdict replay = v.check(cmd(5, kGoto, 1.0), 2 * kSecond);
  EXPECT_FALSE(replay.accepted);
  EXPECT_THAT(replay.reason, HasSubstr("sequence = 5"));
}

TEST(CommandValidator, RejectsAnEmptySender) {
  CommandValidator v(policy());
  const Verdict r = v.check(cmd(1, kStop, 0.0, ""), kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "sender = \"\": must not be empty");
}

TEST(CommandValidator, AnyNonEmptySenderIsAllowedWithoutAList) {
  CommandValidator v(policy());
  EXPECT_TRUE(v.check(cmd(1, kStop, 0.0, "anyone"), kSecond).accepted);
}

TEST(CommandValidator, OnlyListedSendersWhenAListIsConfigured) {
  CommandPolicy p = policy();
  p.allowed_senders = {"console", "plc"};
  CommandValidator v(p);
  EXPECT_TRUE(v.check(cmd(1, kStop, 0.0, "console"), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(1, kStop, 0.0, "plc"), kSecond).accepted);
  const Verdict r = v.check(cmd(1, kEstop, 0.0, "intruder"), kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "sender = \"intruder\": not in dds.commands.allowed_senders");
  EXPECT_EQ(v.senders_tracked(), 2u);  // a refused sender leaves no state behind
}

TEST(CommandValidator, RateLimitsPerSenderInAOneSecondWindow) {
  CommandValidator v(policy());  // 3 per second
  const std::uint64_t t0 = 10 * kSecond;
  EXPECT_TRUE(v.check(cmd(1, kGoto, 1.0), t0).accepted);
  EXPECT_TRUE(v.check(cmd(2, kGoto, 2.0), t0 + 100'000'000).accepted);
  EXPECT_TRUE(v.check(cmd(3, kGoto, 3.0), t0 + 200'000'000).accepted);
  const Verdict fourth = v.check(cmd(4, kGoto, 4.0), t0 + 300'000'000);
  EXPECT_FALSE(fourth.accepted);
  EXPECT_EQ(fourth.reason, "GOTO from \"op\": more than max_per_second = 3 commands in 1 s");
  // Another sender has its own budget.
  EXPECT_TRUE(v.check(cmd(1, kGoto, 1.0, "other"), t0 + 300'000'000).accepted);
  // One second after the first accepted command, one slot is free again.
  EXPECT_FALSE(v.check(cmd(5, kResume), t0 + 999'999'999).accepted);
  EXPECT_TRUE(v.check(cmd(6, kResume), t0 + kSecond).accepted);
  EXPECT_FALSE(v.check(cmd(7, kReset), t0 + kSecond + 1).accepted);
}

TEST(CommandValidator, StopAndEstopAreNeverRateLimited) {
  CommandValidator v(policy());
  const std::uint64_t t0 = 10 * kSecond;
  for (std::uint32_t i = 1; i <= 3; ++i) ASSERT_TRUE(v.check(cmd(i, kGoto, 1.0), t0).accepted);
  ASSERT_FALSE(v.check(cmd(4, kGoto, 1.0), t0).accepted);
  EXPECT_TRUE(v.check(cmd(5, kStop), t0).accepted);
  EXPECT_TRUE(v.check(cmd(6, kEstop), t0).accepted);
  EXPECT_TRUE(v.check(cmd(7, kEstop), t0).accepted);
}

TEST(CommandValidator, ForgetsTheLeastRecentlySeenSenderWhenFull) {
  CommandPolicy p = policy();
  p.max_senders = 2;
  CommandValidator v(p);
  ASSERT_TRUE(v.check(cmd(5, kStop, 0.0, "a"), 1 * kSecond).accepted);
  ASSERT_TRUE(v.check(cmd(5, kStop, 0.0, "b"), 2 * kSecond).accepted);
  ASSERT_TRUE(v.check(cmd(5, kStop, 0.0, "c"), 3 * kSecond).accepted);  // forgets "a"
  EXPECT_EQ(v.senders_tracked(), 2u);
  EXPECT_FALSE(v.check(cmd(5, kStop, 0.0, "b"), 4 * kSecond).accepted);  // still known
}

TEST(CommandValidator, RefusesAnInconsistentPolicyNamingTheField) {
  CommandPolicy p = policy();
  p.x_min_m = 5.0;
  p.x_max_m = 5.0;
  try {
    CommandValidator v(p);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("x_min_m must be < x_max_m"));
  }
  p = policy();
  p.max_per_second = 0;
  EXPECT_THROW(CommandValidator{p}, std::invalid_argument);
  p = policy();
  p.x_max_m = std::numeric_limits<double>::infinity();
  EXPECT_THROW(CommandValidator{p}, std::invalid_argument);
}

}  // namespace
}  // namespace craned::dds
