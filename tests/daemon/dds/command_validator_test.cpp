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
  ASSERT_TRUE(v.check(cmd(5, kResume), kSecond).accepted);
  const Verdict r = v.check(cmd(5, kResume), 2 * kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "sequence = 5 from \"op\": not newer than 5 (repeated or out of order)");
}

TEST(CommandValidator, RejectsAnOlderSequence) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(10, kResume), kSecond).accepted);
  const Verdict r = v.check(cmd(9, kResume), 2 * kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_THAT(r.reason, HasSubstr("sequence = 9"));
}

TEST(CommandValidator, AcceptsAGapInTheSequence) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(10, kResume), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(1000, kResume), 2 * kSecond).accepted);
}

TEST(CommandValidator, SequenceMayWrapAround) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(0xFFFFFFFEu, kResume), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(3, kResume), 2 * kSecond).accepted);  // 3 is newer after the wrap
  EXPECT_FALSE(v.check(cmd(0xFFFFFFFFu, kResume), 3 * kSecond).accepted);  // now old
}

TEST(CommandValidator, SequencesAreCountedPerSender) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(5, kResume, 0.0, "a"), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(5, kResume, 0.0, "b"), kSecond).accepted);
  EXPECT_FALSE(v.check(cmd(5, kResume, 0.0, "a"), kSecond).accepted);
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
  const Verdict r = v.check(cmd(1, kGoto, 1.0, ""), kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "sender = \"\": must not be empty");
}

TEST(CommandValidator, AnyValidSenderIsAllowedWithoutAList) {
  CommandValidator v(policy());
  EXPECT_TRUE(v.check(cmd(1, kReset, 0.0, "anyone"), kSecond).accepted);
  const Verdict bad = v.check(cmd(1, kReset, 0.0, "evil\n\x1b[2J"), kSecond);
  EXPECT_FALSE(bad.accepted);
  // The sender text in the reason is sanitized: no newline, no ESC.
  EXPECT_EQ(bad.reason.find('\n'), std::string::npos);
  EXPECT_EQ(bad.reason.find('\x1b'), std::string::npos);
  EXPECT_THAT(bad.reason, HasSubstr("sender = \"evil\\x0a\\x1b[2J\""));
}

TEST(CommandValidator, OnlyListedSendersWhenAListIsConfigured) {
  CommandPolicy p = policy();
  p.allowed_senders = {"console", "plc"};
  CommandValidator v(p);
  EXPECT_TRUE(v.check(cmd(1, kReset, 0.0, "console"), kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(1, kReset, 0.0, "plc"), kSecond).accepted);
  const Verdict r = v.check(cmd(1, kReset, 0.0, "intruder"), kSecond);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "sender = \"intruder\": not in dds.commands.allowed_senders");
  EXPECT_EQ(v.senders_tracked(), 2u);  // a refused sender leaves no state behind
  // A stop from anyone still gets through (the safe direction).
  EXPECT_TRUE(v.check(cmd(2, kEstop, 0.0, "intruder"), kSecond).accepted);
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

TEST(CommandValidator, NeverForgetsASenderSoAReplayAfterManySendersIsStillRejected) {
  // The attack: 70 fresh names used to push "op" out of the 64-entry
  // table, then op's old command replayed.
  CommandValidator v(policy());  // max_senders 64
  ASSERT_TRUE(v.check(cmd(500, kReset, 0.0, "op"), kSecond).accepted);
  for (int i = 0; i < 70; ++i) {
    (void)v.check(cmd(1, kReset, 0.0, "fresh-" + std::to_string(i)), 2 * kSecond);
  }
  EXPECT_EQ(v.senders_tracked(), 64u);
  const Verdict replay = v.check(cmd(500, kReset, 0.0, "op"), 3 * kSecond);
  EXPECT_FALSE(replay.accepted);
  EXPECT_THAT(replay.reason, HasSubstr("not newer than 500"));
  // The 65th and later names are refused, naming the table; stops still pass.
  const Verdict full = v.check(cmd(1, kGoto, 1.0, "fresh-69"), 4 * kSecond);
  EXPECT_FALSE(full.accepted);
  EXPECT_THAT(full.reason, HasSubstr("sender table full (64 senders"));
  EXPECT_TRUE(v.check(cmd(2, kEstop, 0.0, "fresh-99"), 4 * kSecond).accepted);
  EXPECT_EQ(v.senders_tracked(), 64u);  // stops take no room
}

TEST(CommandValidator, AFarFutureSequenceIsRejectedAndLocksNobodyOut) {
  // The attack: one command about 2^31 ahead.
  CommandValidator v(policy());  // sequence_window 60000
  const std::uint64_t t0 = 100 * kSecond;
  ASSERT_TRUE(v.check(cmd(1000, kReset), t0).accepted);
  const Verdict far = v.check(cmd(1000 + 0x7FFFFFF0u, kReset), t0 + kSecond);
  EXPECT_FALSE(far.accepted);
  EXPECT_THAT(far.reason, HasSubstr("more than sequence_window 60000 + 1000 ms"));
  // Not remembered: the sender's next number, a second later, is accepted.
  EXPECT_TRUE(v.check(cmd(3000, kResume), t0 + 2 * kSecond).accepted);
  // Just inside: the window plus the milliseconds elapsed since the last one.
  EXPECT_TRUE(v.check(cmd(3000 + 60'000 + 5'000, kResume), t0 + 7 * kSecond).accepted);
  EXPECT_FALSE(v.check(cmd(65'000 + 3000 + 60'000 + 1'001, kResume), t0 + 8 * kSecond).accepted);
  // And the stops of a sender are never refused, whatever the number.
  EXPECT_TRUE(v.check(cmd(5, kEstop), t0 + 9 * kSecond).accepted);
  EXPECT_TRUE(v.check(cmd(5, kStop), t0 + 9 * kSecond).accepted);
}

TEST(CommandValidator, AClockBasedSenderFitsTheWindowAfterAnyPause) {
  // crane-cmd's sequence is its wall clock in ms: after a day of silence it
  // is 86.4 million ahead, which the elapsed time allows.
  CommandValidator v(policy());
  const std::uint64_t t0 = 10 * kSecond;
  const std::uint32_t ms0 = 1'700'000'000u;
  ASSERT_TRUE(v.check(cmd(ms0, kReset), t0).accepted);
  const std::uint64_t day = 86'400ULL * kSecond;
  EXPECT_TRUE(v.check(cmd(ms0 + 86'400'000u + 250u, kResume), t0 + day).accepted);
}

TEST(CommandValidator, StopsAreAcceptedFromAnyoneWithAnySequence) {
  CommandValidator v(policy());
  ASSERT_TRUE(v.check(cmd(100, kGoto, 1.0), kSecond).accepted);
  for (std::uint32_t seq : {100u, 50u, 100u, 0x80000000u}) {
    const Verdict r = v.check(cmd(seq, kEstop), kSecond);
    EXPECT_TRUE(r.accepted) << seq;
    EXPECT_EQ(r.record.kind, CommandKind::kEstop);
  }
  const Verdict anon = v.check(cmd(1, kStop, 0.0, ""), kSecond);
  EXPECT_TRUE(anon.accepted);
  EXPECT_STREQ(anon.record.sender, "?");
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
