// DdsBridge end to end on loopback, in one process: records pushed into the
// queues come out as DDS samples, commands written on craned/command reach
// the command queue after validation and are answered by events, and a
// late-joining event reader receives the transient-local history.
//
// Each TEST uses its own DDS domain (ctest runs them in parallel processes).
// Waiting for a sample has a generous timeout; no assertion is about time.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <thread>
#include <type_traits>
#include <vector>

#include "craned.h"
#include "craned/dds/bridge.hpp"

namespace craned::dds {
namespace {

using ::testing::HasSubstr;
using namespace std::chrono_literals;

constexpr auto kPatience = 20s;  // generous: only reached when something is broken
constexpr const char* kCrane = "test-crane";

DdsBridgeConfig bridge_config(std::uint32_t domain) {
  DdsBridgeConfig c;
  c.domain_id = domain;
  c.crane_id = kCrane;
  c.dds_config = loopback_config_xml();
  c.commands.x_min_m = 0.0;
  c.commands.x_max_m = 10.0;
  c.commands.max_per_second = 5;
  return c;
}

// Polls `done` until it holds or the patience runs out.
bool eventually(const std::function<bool()>& done) {
  const auto until = std::chrono::steady_clock::now() + kPatience;
  while (std::chrono::steady_clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return done();
}

// The other side of the wire: a participant with readers and a writer.
class Peer {
 public:
  explicit Peer(std::uint32_t domain) : p_(domain, loopback_config_xml()) {
    state_topic_ = p_.create_topic(&craned_State_desc, kStateTopic, set_state_qos);
    event_topic_ = p_.create_topic(&craned_Event_desc, kEventTopic, set_event_qos);
    command_topic_ = p_.create_topic(&craned_Command_desc, kCommandTopic, set_command_qos);
  }
  dds_entity_t state_reader() { return p_.create_reader(state_topic_, set_state_qos, "state"); }
  dds_entity_t event_reader() { return p_.create_reader(event_topic_, set_event_qos, "event"); }
  dds_entity_t command_writer() {
    const dds_entity_t w = p_.create_writer(command_topic_, set_command_qos, "command");
    // Wait for the bridge's command reader, or the sample would be lost.
    EXPECT_TRUE(eventually([&] {
      dds_publication_matched_status_t st{};
      return dds_get_publication_matched_status(w, &st) >= 0 && st.current_count > 0;
    }));
    return w;
  }
  dds_entity_t topic_of_state() const { return state_topic_; }

 private:
  Participant p_;
  dds_entity_t state_topic_, event_topic_, command_topic_;
};

template <typename Sample>
std::vector<Sample> take(dds_entity_t reader) {
  constexpr std::uint32_t kBatch = 64;
  std::vector<Sample> buf(kBatch);
  void* ptrs[kBatch];
  dds_sample_info_t infos[kBatch];
  for (std::uint32_t i = 0; i < kBatch; ++i) ptrs[i] = &buf[i];
  const dds_return_t n = dds_take(reader, ptrs, infos, kBatch, kBatch);
  EXPECT_GE(n, 0) << dds_strretcode(-n);
  std::vector<Sample> out;
  for (dds_return_t i = 0; i < n; ++i) {
    if (infos[i].valid_data) out.push_back(buf[i]);
  }
  return out;
}

// Takes events until one satisfies `match`; all taken are appended to `seen`.
bool wait_event(dds_entity_t reader, const std::function<bool(const craned_Event&)>& match,
                craned_Event& found, std::vector<craned_Event>* seen = nullptr) {
  return eventually([&] {
    for (const craned_Event& e : take<craned_Event>(reader)) {
      if (seen != nullptr) seen->push_back(e);
      if (match(e)) {
        found = e;
        return true;
      }
    }
    return false;
  });
}

craned_Command command(std::uint32_t sequence, std::uint8_t kind, double target_m,
                       const char* crane = kCrane, const char* sender = "tester") {
  craned_Command c{};
  set_text(c.crane_id, crane);
  c.sequence = sequence;
  c.kind = kind;
  c.target_m = target_m;
  set_text(c.sender, sender);
  return c;
}

bool answers(const craned_Event& e, std::uint32_t sequence) {
  return (e.kind == craned_EVENT_COMMAND_ACCEPTED || e.kind == craned_EVENT_COMMAND_REJECTED) &&
         e.command_sequence == sequence;
}

TEST(DdsLoopback, TopicNamesWithSlashesAreAccepted) {
  Participant p(71, loopback_config_xml());
  const dds_entity_t topic = p.create_topic(&craned_State_desc, kStateTopic, set_state_qos);
  char name[64] = {};
  ASSERT_GE(dds_get_name(topic, name, sizeof name), 0);
  EXPECT_STREQ(name, "craned/state");
}

TEST(DdsLoopback, StateRecordIsPublishedByThePublisherThread) {
  auto channels = std::make_unique<RtChannels>();
  DdsBridge bridge(bridge_config(72), *channels);
  Peer peer(72);
  const dds_entity_t reader = peer.state_reader();
  bridge.start();

  // Every field of the table gets its own value (walked, so that a field
  // added to the table is checked without touching this test).
  StateRecord r;
  double next = 1.0;
  auto set = [&](const records::FieldInfo&, auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (std::is_same_v<T, Mode>) {
      v = Mode::kMoving;
    } else if constexpr (std::is_same_v<T, bool>) {
      v = true;
    } else if constexpr (std::is_same_v<T, double>) {
      v = next + 0.25;
    } else {
      v = static_cast<T>(next);
    }
    next += 1.0;
  };
  records::for_each_dds_field(r, set);
  // Best effort: push one record per try until one arrives.
  craned_State got{};
  std::uint64_t cycle = 0;
  const bool arrived = eventually([&] {
    r.cycle = ++cycle;
    channels->state.try_push(r);
    std::this_thread::sleep_for(20ms);
    const auto samples = take<craned_State>(reader);
    if (samples.empty()) return false;
    got = samples.back();
    return true;
  });
  ASSERT_TRUE(arrived);
  EXPECT_STREQ(got.crane_id, kCrane);
  EXPECT_GE(got.cycle, 1u);
  // Every other field as pushed.
  std::vector<double> sent, received;
  auto value = [](std::vector<double>& out) {
    return [&out](const records::FieldInfo& f, const auto& v) {
      if (std::string(f.name) == "cycle") return;  // counted up per try
      out.push_back(static_cast<double>(v));
    };
  };
  records::for_each_dds_field(r, value(sent));
  records::for_each_dds_field(got, value(received));
  EXPECT_EQ(received, sent);
  EXPECT_EQ(got.mode, craned_MODE_MOVING);
  EXPECT_GE(bridge.stats().states_published, 1u);
}

TEST(DdsLoopback, AcceptedCommandReachesTheQueueAndIsAnswered) {
  auto channels = std::make_unique<RtChannels>();
  DdsBridge bridge(bridge_config(73), *channels);
  Peer peer(73);
  const dds_entity_t events = peer.event_reader();
  bridge.start();
  const dds_entity_t writer = peer.command_writer();

  // The state the answer should carry.
  StateRecord s;
  s.mode = Mode::kIdle;
  s.x_m = 2.0;
  channels->state.try_push(s);
  ASSERT_TRUE(eventually([&] { return bridge.stats().states_published >= 1; }));

  const craned_Command c = command(42, craned_COMMAND_GOTO, 3.5);
  ASSERT_GE(dds_write(writer, &c), 0);

  CommandRecord got;
  ASSERT_TRUE(eventually([&] { return channels->commands.try_pop(got); }));
  EXPECT_EQ(got.kind, CommandKind::kGoto);
  EXPECT_EQ(got.sequence, 42u);
  EXPECT_EQ(got.target_m, 3.5);
  EXPECT_STREQ(got.sender, "tester");

  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return answers(x, 42); }, e));
  EXPECT_EQ(e.kind, craned_EVENT_COMMAND_ACCEPTED);
  EXPECT_STREQ(e.crane_id, kCrane);
  EXPECT_STREQ(e.command_sender, "tester");
  EXPECT_STREQ(e.reason, "GOTO target_m = 3.5 m");
  EXPECT_EQ(e.value, 3.5);
  EXPECT_EQ(e.mode_from, craned_MODE_IDLE);
  EXPECT_EQ(e.x_m, 2.0);
  EXPECT_EQ(bridge.stats().commands_accepted, 1u);
}

TEST(DdsLoopback, RejectedCommandsAreAnsweredAndNeverQueued) {
  auto channels = std::make_unique<RtChannels>();
  DdsBridge bridge(bridge_config(74), *channels);
  Peer peer(74);
  const dds_entity_t events = peer.event_reader();
  bridge.start();
  const dds_entity_t writer = peer.command_writer();

  const craned_Command out_of_range = command(1, craned_COMMAND_GOTO, 12.5);
  const craned_Command unknown_kind = command(2, 9, 0.0);
  const craned_Command repeated = command(2, craned_COMMAND_STOP, 0.0);
  ASSERT_GE(dds_write(writer, &out_of_range), 0);
  ASSERT_GE(dds_write(writer, &unknown_kind), 0);
  ASSERT_GE(dds_write(writer, &repeated), 0);

  std::vector<craned_Event> seen;
  craned_Event last{};
  ASSERT_TRUE(wait_event(
      events,
      [&](const craned_Event&) {
        int answered = 0;
        for (const auto& x : seen) answered += answers(x, 1) || answers(x, 2);
        return answered == 3;
      },
      last, &seen));
  std::vector<std::string> reasons;
  for (const auto& x : seen) {
    if (!answers(x, 1) && !answers(x, 2)) continue;
    EXPECT_EQ(x.kind, craned_EVENT_COMMAND_REJECTED) << x.reason;
    reasons.emplace_back(x.reason);
  }
  ASSERT_EQ(reasons.size(), 3u);
  EXPECT_EQ(reasons[0], "target_m = 12.5: outside the travel limits [0, 10] m");
  EXPECT_THAT(reasons[1], HasSubstr("kind = 9: unknown"));
  EXPECT_THAT(reasons[2], HasSubstr("sequence = 2 from \"tester\": not newer than 2"));
  EXPECT_EQ(channels->commands.size(), 0u);
  EXPECT_EQ(bridge.stats().commands_rejected, 3u);
}

TEST(DdsLoopback, CommandsForAnotherCraneAreIgnored) {
  auto channels = std::make_unique<RtChannels>();
  DdsBridge bridge(bridge_config(75), *channels);
  Peer peer(75);
  const dds_entity_t events = peer.event_reader();
  bridge.start();
  const dds_entity_t writer = peer.command_writer();

  const craned_Command theirs = command(1, craned_COMMAND_ESTOP, 0.0, "other-crane");
  const craned_Command ours = command(2, craned_COMMAND_STOP, 0.0);
  ASSERT_GE(dds_write(writer, &theirs), 0);
  ASSERT_GE(dds_write(writer, &ours), 0);

  std::vector<craned_Event> seen;
  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return answers(x, 2); }, e, &seen));
  EXPECT_EQ(e.kind, craned_EVENT_COMMAND_ACCEPTED);
  for (const auto& x : seen) EXPECT_FALSE(answers(x, 1)) << x.reason;
  EXPECT_EQ(bridge.stats().commands_other_crane, 1u);
  CommandRecord got;
  ASSERT_TRUE(channels->commands.try_pop(got));
  EXPECT_EQ(got.kind, CommandKind::kStop);
  EXPECT_FALSE(channels->commands.try_pop(got));
}

TEST(DdsLoopback, LateJoiningEventReaderGetsTheHistory) {
  auto channels = std::make_unique<RtChannels>();
  DdsBridge bridge(bridge_config(76), *channels);
  bridge.start();  // publishes STARTED (event 1)
  StateRecord s;
  s.x_m = 4.0;
  for (int i = 0; i < 3; ++i) {
    const EventRecord e = make_event(EventKind::kModeChange, 1000 + i, Mode::kIdle, Mode::kMoving,
                                     s, i, "event " + std::to_string(i));
    ASSERT_TRUE(channels->events.try_push(e));
  }
  ASSERT_TRUE(eventually([&] { return bridge.stats().events_published >= 4; }));

  // Only now does a reader appear (in a participant created after the events).
  Peer late(76);
  const dds_entity_t events = late.event_reader();
  std::vector<craned_Event> seen;
  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return x.sequence == 4; }, e, &seen));
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_EQ(seen[0].kind, craned_EVENT_STARTED);
  for (std::uint32_t i = 0; i < 4; ++i) EXPECT_EQ(seen[i].sequence, i + 1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(seen[i + 1].kind, craned_EVENT_MODE_CHANGE);
    EXPECT_EQ(seen[i + 1].mode_from, craned_MODE_IDLE);
    EXPECT_EQ(seen[i + 1].mode_to, craned_MODE_MOVING);
    EXPECT_EQ(seen[i + 1].x_m, 4.0);
    EXPECT_EQ(seen[i + 1].value, i);
    EXPECT_EQ(std::string(seen[i + 1].reason), "event " + std::to_string(i));
  }
}

TEST(DdsLoopback, StopPublishesWhatIsQueuedAndAStoppingEvent) {
  auto channels = std::make_unique<RtChannels>();
  DdsBridge bridge(bridge_config(77), *channels);
  Peer peer(77);
  const dds_entity_t events = peer.event_reader();
  bridge.start();
  StateRecord s;
  ASSERT_TRUE(channels->events.try_push(
      make_event(EventKind::kFault, 5, Mode::kMoving, Mode::kFault, s, 0, "encoder stale")));
  bridge.stop();
  bridge.stop();  // idempotent

  std::vector<craned_Event> seen;
  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return x.kind == craned_EVENT_STOPPING; }, e, &seen));
  bool fault_seen = false;
  for (const auto& x : seen) fault_seen |= x.kind == craned_EVENT_FAULT;
  EXPECT_TRUE(fault_seen);
}

TEST(DdsLoopback, ABadCraneIdIsRefusedNamingTheField) {
  auto channels = std::make_unique<RtChannels>();
  DdsBridgeConfig c = bridge_config(78);
  c.crane_id = "has space";
  try {
    DdsBridge bridge(c, *channels);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("crane_id = \"has space\""));
  }
}

}  // namespace
}  // namespace craned::dds
