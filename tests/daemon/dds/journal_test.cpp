// The journal's story (JournalSink), the event thread that feeds it
// (EventHub, also without DDS) and the loop's verdicts (CycleCommands): no
// DDS, time passed in.
#include "craned/dds/journal.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "craned/dds/event_hub.hpp"
#include "craned/dds/verdicts.hpp"

namespace craned::dds {
namespace {

using ::testing::HasSubstr;
using Line = std::pair<spdlog::level::level_enum, std::string>;
constexpr std::uint64_t kSecond = 1'000'000'000ULL;

struct Captured {
  std::vector<Line> lines;
  JournalSink::Writer writer() {
    return [this](spdlog::level::level_enum l, const std::string& t) { lines.emplace_back(l, t); };
  }
};

EventRecord event(EventKind kind, const char* reason = "", double value = 0.0) {
  StateRecord s;
  s.x_m = 0.45;
  s.v_mps = 0.3;
  s.obstacle_present = true;
  s.obstacle_distance_m = 1.23;
  s.zone_length_m = 1.5;
  return make_event(kind, 1, Mode::kMoving, Mode::kMoving, s, value, reason);
}

TEST(Journal, FaultsAreErrorsWithTheirCauseAndBrakeDecisionsCarrySpeedZoneAndDistance) {
  Captured c;
  JournalSink j({}, c.writer());
  j.on_event(event(EventKind::kFault, "drive feedback stale"), kSecond);
  EventRecord to_fault = event(EventKind::kModeChange);
  to_fault.mode_to = Mode::kFault;
  j.on_event(to_fault, kSecond);
  j.on_event(event(EventKind::kBrakeDecision, "obstacle inside the danger zone", 1.23), kSecond);
  EventRecord clear = event(EventKind::kFaultInputsClear, "fault inputs cleared");
  clear.mode_to = Mode::kFault;
  j.on_event(clear, kSecond);
  j.on_event(event(EventKind::kOverrun, "overran", 0.0032), kSecond);
  ASSERT_EQ(c.lines.size(), 5u);
  EXPECT_EQ(c.lines[0].first, spdlog::level::err);
  EXPECT_THAT(c.lines[0].second, HasSubstr("fault: drive feedback stale"));
  EXPECT_EQ(c.lines[1].first, spdlog::level::warn);
  EXPECT_THAT(c.lines[1].second, HasSubstr("mode MOVING -> FAULT"));
  EXPECT_EQ(c.lines[2].first, spdlog::level::warn);
  EXPECT_THAT(c.lines[2].second,
              HasSubstr("obstacle at 1.230 m inside the danger zone of 1.500 m"));
  EXPECT_THAT(c.lines[2].second, HasSubstr("v = 0.300 m/s"));
  EXPECT_THAT(c.lines[3].second, HasSubstr("stays latched until RESET"));
  EXPECT_THAT(c.lines[4].second, HasSubstr("overran its period by 3.200 ms"));
}

TEST(Journal, VerdictsNameTheCommandAndTheSenderSanitized) {
  Captured c;
  JournalSink j({}, c.writer());
  EventRecord r = event(EventKind::kCommandRejected, "RESET rejected: sequence = 3 ...");
  r.command_sequence = 3;
  set_text(r.command_sender, "evil\n\x1b[31m");
  j.on_event(r, kSecond);
  ASSERT_EQ(c.lines.size(), 1u);
  EXPECT_EQ(c.lines[0].first, spdlog::level::warn);
  EXPECT_EQ(c.lines[0].second.find('\n'), std::string::npos);
  EXPECT_EQ(c.lines[0].second.find('\x1b'), std::string::npos);
  EXPECT_THAT(c.lines[0].second, HasSubstr("#3 from \"evil\\x0a\\x1b[31m\" rejected"));
}

TEST(Journal, AFloodIsRateLimitedAndReportedWithItsCount) {
  Captured c;
  JournalLimits limits;  // burst 20, 1 a second
  JournalSink j(limits, c.writer());
  // 10 000 rejected commands in one second, each with its own text.
  for (int i = 0; i < 10'000; ++i) {
    EventRecord r = event(EventKind::kCommandRejected, "GOTO rejected: command queue full");
    r.command_sequence = static_cast<std::uint32_t>(i);
    j.on_event(r, kSecond + static_cast<std::uint64_t>(i) * 100'000);
  }
  EXPECT_LE(c.lines.size(), 21u);
  EXPECT_EQ(j.written() + j.suppressed(), 10'000u);
  // A fault in the middle of the flood still gets its line: every kind has its own budget.
  j.on_event(event(EventKind::kFault, "swing sensor stale"), 2 * kSecond);
  EXPECT_EQ(c.lines.back().first, spdlog::level::err);
  // Later, the held-back count is reported once.
  j.flush(20 * kSecond);
  bool reported = false;
  for (const auto& [lvl, text] : c.lines) {
    reported |= text.find("COMMAND_REJECTED events held back") != std::string::npos;
  }
  EXPECT_TRUE(reported);
  const std::size_t n = c.lines.size();
  j.flush(30 * kSecond);
  EXPECT_EQ(c.lines.size(), n) << "reported only once";
}

TEST(Journal, IdenticalLinesAreCountedNotRepeated) {
  Captured c;
  JournalSink j({}, c.writer());
  for (int i = 0; i < 5; ++i) j.on_event(event(EventKind::kInfo, "arrived"), kSecond + i);
  EXPECT_EQ(c.lines.size(), 1u);
  EXPECT_EQ(j.suppressed(), 4u);
}

TEST(EventHub, FansOutTheLoopsEventsAndPostedOnesToEverySinkInOrder) {
  EventQueue q;
  EventHub hub(q);
  Captured c1, c2;
  JournalSink a({}, c1.writer()), b({}, c2.writer());
  hub.add_sink(a);
  hub.add_sink(b);
  ASSERT_TRUE(q.try_push(event(EventKind::kFault, "scanner stale")));
  ASSERT_TRUE(hub.post(event(EventKind::kStopping, "craned stopping")));
  hub.drain_once();  // what the hub thread does every few ms
  ASSERT_EQ(c1.lines.size(), 2u);
  EXPECT_EQ(c1.lines, c2.lines);
  EXPECT_THAT(c1.lines[0].second, HasSubstr("scanner stale"));  // the loop's first
  EXPECT_THAT(c1.lines[1].second, HasSubstr("craned stopping"));
  EXPECT_EQ(hub.delivered(), 2u);
}

TEST(EventHub, ThreadDeliversAndStopDrains) {
  EventQueue q;
  EventHub hub(q, std::chrono::milliseconds(1));
  Captured c;
  JournalSink j({}, c.writer());
  hub.add_sink(j);
  hub.start();
  ASSERT_TRUE(q.try_push(event(EventKind::kModeChange)));
  ASSERT_TRUE(hub.post(event(EventKind::kStopping, "craned stopping")));
  hub.stop();
  EXPECT_EQ(hub.delivered(), 2u);
  EXPECT_EQ(c.lines.size(), 2u);
}

CommandRecord record(CommandKind kind, std::uint32_t seq, const char* sender = "op") {
  CommandRecord r;
  r.kind = kind;
  r.sequence = seq;
  r.target_m = kind == CommandKind::kGoto ? 2.5 : 0.0;
  set_text(r.sender, sender);
  return r;
}

TEST(CycleCommands, OneVerdictPerCommandWithItsSequenceSenderAndReason) {
  CycleCommands cycle;
  cycle.add(record(CommandKind::kEstop, 1, "a"));
  cycle.add(record(CommandKind::kGoto, 2));
  cycle.add(record(CommandKind::kGoto, 3));
  cycle.add(record(CommandKind::kResume, 4));
  cycle.add(record(CommandKind::kStop, 5, "b"));
  EXPECT_TRUE(
      cycle.refuse(CommandKind::kResume, "RESUME refused: corridor clear for 0.4 s of 2.0 s"));
  EXPECT_FALSE(cycle.refuse(CommandKind::kReset, "none taken"));
  std::vector<EventRecord> out;
  StateRecord s;
  cycle.finish(7, Mode::kMoving, Mode::kEstop, s, [&](const EventRecord& e) { out.push_back(e); });
  ASSERT_EQ(out.size(), 5u);
  EXPECT_EQ(out[0].kind, EventKind::kCommandApplied);
  EXPECT_STREQ(out[0].command_sender, "a");
  EXPECT_STREQ(out[0].reason, "ESTOP applied");
  EXPECT_EQ(out[1].kind, EventKind::kCommandRefused);
  EXPECT_STREQ(out[1].reason, "GOTO refused: superseded by GOTO #3 from op");
  EXPECT_EQ(out[2].kind, EventKind::kCommandApplied);
  EXPECT_STREQ(out[2].reason, "GOTO target_m = 2.5 m applied");
  EXPECT_EQ(out[2].value, 2.5);
  EXPECT_EQ(out[3].kind, EventKind::kCommandRefused);
  EXPECT_STREQ(out[3].reason, "RESUME refused: corridor clear for 0.4 s of 2.0 s");
  EXPECT_EQ(out[3].command_sequence, 4u);
  EXPECT_EQ(out[4].kind, EventKind::kCommandApplied);  // both stops act
  for (const auto& e : out) {
    EXPECT_EQ(e.mode_from, Mode::kMoving);
    EXPECT_EQ(e.mode_to, Mode::kEstop);
  }
}

TEST(CycleCommands, HoldsEveryCommandBothQueuesCanDeliverInACycle) {
  CycleCommands cycle;
  for (std::size_t i = 0; i < CycleCommands::kCapacity; ++i) {
    ASSERT_TRUE(cycle.add(record(CommandKind::kStop, static_cast<std::uint32_t>(i))));
  }
  EXPECT_FALSE(cycle.add(record(CommandKind::kStop, 999)));
}

}  // namespace
}  // namespace craned::dds
