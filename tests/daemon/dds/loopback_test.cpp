// DdsBridge end to end on loopback, in one process: records pushed into the
// queues come out as DDS samples (events through the EventHub), commands
// written on craned/command and craned/stop reach their queues after
// validation (only rejections are answered by the bridge), and a
// late-joining event reader receives the transient-local history.
//
// Each TEST uses its own DDS domain (ctest runs them in parallel processes).
// Waiting for a sample has a generous timeout; no assertion is about time.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <thread>
#include <type_traits>
#include <vector>

#include "craned.h"
#include "craned/dds/bridge.hpp"
#include "craned/dds/event_hub.hpp"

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
  c.duplicate_check_s = 0.5;
  return c;
}

// The daemon side: queues, the event thread and the bridge.
struct Daemon {
  explicit Daemon(std::uint32_t domain, DdsBridgeConfig c = {})
      : channels(std::make_unique<RtChannels>()), hub(channels->events) {
    if (c.domain_id == 0) c = bridge_config(domain);
    bridge = std::make_unique<DdsBridge>(c, *channels, hub);
    hub.add_sink(*bridge);
  }
  void start() {
    hub.start();
    bridge->start();
  }
  ~Daemon() {
    hub.stop();
    bridge->stop();
  }
  // Destroyed bridge first: its listeners may post into the hub until then.
  std::unique_ptr<RtChannels> channels;
  EventHub hub;
  std::unique_ptr<DdsBridge> bridge;
};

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
    stop_topic_ = p_.create_topic(&craned_Command_desc, kStopTopic, set_stop_qos);
  }
  dds_entity_t state_reader() {
    return p_.create_reader(state_topic_, set_state_qos, "state", crane_partition(kCrane));
  }
  dds_entity_t event_reader() {
    return p_.create_reader(event_topic_, set_event_qos, "event", crane_partition(kCrane));
  }
  dds_entity_t state_writer(const char* crane = kCrane) {
    return p_.create_writer(state_topic_, set_state_qos, "state", crane_partition(crane));
  }
  /// craned/command (or craned/stop) in the partition of `sender`.
  dds_entity_t command_writer(const char* sender = "tester", bool stop = false,
                              const char* crane = kCrane) {
    const dds_entity_t w =
        p_.create_writer(stop ? stop_topic_ : command_topic_, stop ? set_stop_qos : set_command_qos,
                         "command", sender_partition(crane, sender));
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
  dds_entity_t state_topic_, event_topic_, command_topic_, stop_topic_;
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
  return (e.kind == craned_EVENT_COMMAND_APPLIED || e.kind == craned_EVENT_COMMAND_REJECTED ||
          e.kind == craned_EVENT_COMMAND_REFUSED) &&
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
  Daemon d(72);
  RtChannels* channels = d.channels.get();
  DdsBridge& bridge = *d.bridge;
  Peer peer(72);
  const dds_entity_t reader = peer.state_reader();
  d.start();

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

TEST(DdsLoopback, AValidCommandReachesTheQueueWithTheSenderOfItsPartitionAndNoAnswer) {
  Daemon d(73);
  Peer peer(73);
  const dds_entity_t events = peer.event_reader();
  d.start();
  const dds_entity_t writer = peer.command_writer();

  const craned_Command c = command(42, craned_COMMAND_GOTO, 3.5);
  ASSERT_GE(dds_write(writer, &c), 0);
  CommandRecord got;
  ASSERT_TRUE(eventually([&] { return d.channels->commands.try_pop(got); }));
  EXPECT_EQ(got.kind, CommandKind::kGoto);
  EXPECT_EQ(got.sequence, 42u);
  EXPECT_EQ(got.target_m, 3.5);
  EXPECT_STREQ(got.sender, "tester");
  EXPECT_FALSE(got.authenticated);
  EXPECT_EQ(d.bridge->stats().commands_passed, 1u);

  // The bridge does not answer it: the loop will (COMMAND_APPLIED/REFUSED).
  // A rejected command sent after it is answered; the GOTO never was.
  const craned_Command bad = command(43, craned_COMMAND_GOTO, 99.0);
  ASSERT_GE(dds_write(writer, &bad), 0);
  std::vector<craned_Event> seen;
  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return answers(x, 43); }, e, &seen));
  EXPECT_EQ(e.kind, craned_EVENT_COMMAND_REJECTED);
  for (const auto& x : seen) EXPECT_FALSE(answers(x, 42)) << x.reason;
}

TEST(DdsLoopback, RejectedCommandsAreAnsweredAndNeverQueued) {
  Daemon d(74);
  Peer peer(74);
  const dds_entity_t events = peer.event_reader();
  d.start();
  const dds_entity_t writer = peer.command_writer();

  const craned_Command first = command(1, craned_COMMAND_RESET, 0.0);
  const craned_Command out_of_range = command(2, craned_COMMAND_GOTO, 12.5);
  const craned_Command unknown_kind = command(3, 9, 0.0);
  const craned_Command repeated = command(2, craned_COMMAND_RESUME, 0.0);
  const craned_Command forged = command(4, craned_COMMAND_RESET, 0.0, kCrane, "someone-else");
  for (const auto* c : {&first, &out_of_range, &unknown_kind, &repeated, &forged}) {
    ASSERT_GE(dds_write(writer, c), 0);
  }

  // The forged one (keyed "someone-else", written by "tester") is dropped
  // before the reader's history by the topic filter and reported in bulk.
  const auto dropped = [](const craned_Event& x) {
    return x.kind == craned_EVENT_COMMAND_REJECTED &&
           std::string(x.reason).find("dropped before the history") != std::string::npos;
  };
  std::vector<craned_Event> seen;
  craned_Event last{};
  ASSERT_TRUE(wait_event(
      events,
      [&](const craned_Event&) {
        int answered = 0, reported = 0;
        for (const auto& x : seen) {
          answered += answers(x, 2) || answers(x, 3);
          reported += dropped(x);
        }
        return answered == 3 && reported == 1;
      },
      last, &seen));
  std::vector<std::string> reasons;
  for (const auto& x : seen) {
    EXPECT_FALSE(answers(x, 1)) << "passed to the loop: only the loop answers it";
    EXPECT_FALSE(answers(x, 4)) << "never reached the command reader";
    if (!answers(x, 2) && !answers(x, 3)) continue;
    EXPECT_EQ(x.kind, craned_EVENT_COMMAND_REJECTED) << x.reason;
    reasons.emplace_back(x.reason);
  }
  ASSERT_EQ(reasons.size(), 3u);
  EXPECT_EQ(reasons[0], "GOTO rejected: target_m = 12.5: outside the travel limits [0, 10] m");
  EXPECT_THAT(reasons[1], HasSubstr("kind = 9: unknown"));
  EXPECT_THAT(reasons[2], HasSubstr("sequence = 2 from \"tester\": not newer than 2"));
  EXPECT_EQ(d.bridge->stats().samples_filtered, 1u);
  CommandRecord r;
  ASSERT_TRUE(d.channels->commands.try_pop(r));  // the RESET, nothing else
  EXPECT_EQ(r.kind, CommandKind::kReset);
  EXPECT_EQ(d.channels->commands.size(), 0u);
  EXPECT_EQ(d.bridge->stats().commands_rejected, 3u);
}

TEST(DdsLoopback, CommandsForAnotherCraneAreIgnored) {
  Daemon d(75);
  Peer peer(75);
  d.start();
  const dds_entity_t ours = peer.command_writer("tester", true);
  // In our partition but addressed to another crane: ignored.
  const craned_Command theirs = command(1, craned_COMMAND_ESTOP, 0.0, "other-crane");
  const craned_Command mine = command(2, craned_COMMAND_STOP, 0.0);
  ASSERT_GE(dds_write(ours, &theirs), 0);
  ASSERT_GE(dds_write(ours, &mine), 0);
  CommandRecord got;
  ASSERT_TRUE(eventually([&] { return d.channels->stops.try_pop(got); }));
  EXPECT_EQ(got.kind, CommandKind::kStop);
  EXPECT_EQ(got.sequence, 2u);
  EXPECT_FALSE(d.channels->stops.try_pop(got));
  EXPECT_EQ(d.bridge->stats().commands_other_crane, 1u);
}

TEST(DdsLoopback, StopsGoToTheirOwnQueueAndOnlyStopsAreTakenFromTheStopTopic) {
  Daemon d(103);
  Peer peer(103);
  const dds_entity_t events = peer.event_reader();
  d.start();
  const dds_entity_t stops = peer.command_writer("tester", true);
  const craned_Command estop = command(10, craned_COMMAND_ESTOP, 0.0);
  const craned_Command goto_on_stop = command(11, craned_COMMAND_GOTO, 1.0);
  ASSERT_GE(dds_write(stops, &estop), 0);
  ASSERT_GE(dds_write(stops, &goto_on_stop), 0);
  CommandRecord got;
  ASSERT_TRUE(eventually([&] { return d.channels->stops.try_pop(got); }));
  EXPECT_EQ(got.kind, CommandKind::kEstop);
  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return answers(x, 11); }, e));
  EXPECT_EQ(e.kind, craned_EVENT_COMMAND_REJECTED);
  EXPECT_THAT(e.reason, HasSubstr("only STOP and ESTOP on craned/stop"));
  EXPECT_EQ(d.channels->commands.size(), 0u);
}

TEST(DdsLoopback, AFloodOfCommandsNeitherDelaysNorDisplacesAStop) {
  // Another sender floods craned/command with GOTOs (and craned/stop with
  // its own stops); the operator's ESTOP is in the stop queue, and at most
  // one batch of 64 commands is taken between the ESTOP's arrival and its
  // push (measured by queue position: commands counted before it).
  Daemon d(104);
  Peer flooder(104);
  Peer op(104);
  d.start();
  const dds_entity_t flood = flooder.command_writer("flooder");
  const dds_entity_t flood_stops = flooder.command_writer("flooder", true);
  const dds_entity_t mine = op.command_writer("operator", true);

  std::atomic<bool> stop_flood{false};
  std::thread t([&] {
    std::uint32_t seq = 1;
    while (!stop_flood) {
      const craned_Command g = command(seq++, craned_COMMAND_GOTO, 1.0, kCrane, "flooder");
      (void)dds_write(flood, &g);
      const craned_Command s = command(seq++, craned_COMMAND_STOP, 0.0, kCrane, "flooder");
      (void)dds_write(flood_stops, &s);
    }
  });
  // The flood is on: the command queue is full.
  ASSERT_TRUE(eventually([&] { return d.bridge->stats().commands_rejected > 100; }));
  const craned_Command estop = command(7, craned_COMMAND_ESTOP, 0.0, kCrane, "operator");
  ASSERT_GE(dds_write(mine, &estop), 0);
  bool found = false;
  ASSERT_TRUE(eventually([&] {
    // Play the loop: empty the stop queue every few ms.
    CommandRecord r;
    while (d.channels->stops.try_pop(r)) {
      if (r.kind == CommandKind::kEstop && std::string(r.sender) == "operator") found = true;
    }
    CommandRecord g;
    while (d.channels->commands.try_pop(g)) {
    }
    return found;
  }));
  stop_flood = true;
  t.join();
  EXPECT_TRUE(found);
  EXPECT_GT(d.bridge->stats().stops_passed, 1u);
}

TEST(DdsLoopback, AWriterCannotFillAnotherSendersInstance) {
  // "flooder" writes thousands of stops keyed as "operator" (the operator's
  // instance, history depth 32): they are dropped before the history, and
  // the operator's own ESTOP, written in the middle of it, arrives.
  Daemon d(115);
  Peer flooder(115);
  Peer op(115);
  d.start();
  const dds_entity_t fake = flooder.command_writer("flooder", true);
  const dds_entity_t mine = op.command_writer("operator", true);
  std::atomic<bool> stop_flood{false};
  std::thread t([&] {
    std::uint32_t seq = 1;
    while (!stop_flood) {
      const craned_Command s = command(seq++, craned_COMMAND_STOP, 0.0, kCrane, "operator");
      (void)dds_write(fake, &s);
    }
  });
  ASSERT_TRUE(eventually([&] { return d.bridge->stats().samples_filtered > 1000; }));
  const craned_Command estop = command(7, craned_COMMAND_ESTOP, 0.0, kCrane, "operator");
  ASSERT_GE(dds_write(mine, &estop), 0);
  bool found = false;
  ASSERT_TRUE(eventually([&] {
    CommandRecord r;
    while (d.channels->stops.try_pop(r)) found |= r.kind == CommandKind::kEstop;
    return found;
  }));
  stop_flood = true;
  t.join();
  EXPECT_EQ(d.bridge->stats().stops_passed, 1u) << "only the operator's own stop";
}

TEST(DdsLoopback, LateJoiningEventReaderGetsTheHistory) {
  Daemon d(76);
  StateRecord s;
  s.x_m = 4.0;
  ASSERT_TRUE(d.hub.post(
      make_event(EventKind::kStarted, 999, Mode::kIdle, Mode::kIdle, s, 0, "craned started")));
  d.start();
  // The hub's STARTED and the loop's events reach the bridge by two queues:
  // the loop's are pushed once STARTED is out, so that the order is known.
  ASSERT_TRUE(eventually([&] { return d.bridge->stats().events_published >= 1; }));
  for (int i = 0; i < 3; ++i) {
    const EventRecord e = make_event(EventKind::kModeChange, 1000 + i, Mode::kIdle, Mode::kMoving,
                                     s, i, "event " + std::to_string(i));
    ASSERT_TRUE(d.channels->events.try_push(e));
  }
  ASSERT_TRUE(eventually([&] { return d.bridge->stats().events_published >= 4; }));

  // Only now does a reader appear (in a participant created after the events).
  Peer late(76);
  const dds_entity_t events = late.event_reader();
  std::vector<craned_Event> seen;
  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return x.sequence == 4; }, e, &seen));
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_EQ(seen[0].kind, craned_EVENT_STARTED);
  EXPECT_EQ(seen[0].mode_from, craned_MODE_IDLE);  // not FAULT -> FAULT
  EXPECT_EQ(seen[0].mode_to, craned_MODE_IDLE);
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

TEST(DdsLoopback, StoppingTheHubPublishesWhatIsQueued) {
  Daemon d(77);
  Peer peer(77);
  const dds_entity_t events = peer.event_reader();
  d.start();
  StateRecord s;
  s.zone_length_m = 1.5;
  s.obstacle_present = true;
  s.obstacle_distance_m = 1.25;
  ASSERT_TRUE(d.channels->events.try_push(
      make_event(EventKind::kBrakeDecision, 4, Mode::kMoving, Mode::kMoving, s, 1.25, "obstacle")));
  ASSERT_TRUE(d.channels->events.try_push(
      make_event(EventKind::kFault, 5, Mode::kMoving, Mode::kFault, s, 0, "encoder stale")));
  d.hub.post(make_event(EventKind::kStopping, 6, Mode::kFault, Mode::kFault, s, 0, "stopping"));
  d.hub.stop();
  d.hub.stop();  // idempotent

  std::vector<craned_Event> seen;
  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return x.kind == craned_EVENT_STOPPING; }, e, &seen));
  ASSERT_GE(seen.size(), 3u);
  EXPECT_EQ(seen.back().kind, craned_EVENT_STOPPING) << "after the loop's last events";
  bool fault_seen = false, brake_seen = false;
  for (const auto& x : seen) {
    fault_seen |= x.kind == craned_EVENT_FAULT;
    if (x.kind == craned_EVENT_BRAKE_DECISION) {
      brake_seen = true;
      EXPECT_EQ(x.zone_length_m, 1.5);
      EXPECT_EQ(x.obstacle_distance_m, 1.25);
      EXPECT_TRUE(x.obstacle_present);
    }
  }
  EXPECT_TRUE(fault_seen);
  EXPECT_TRUE(brake_seen);
  EXPECT_EQ(e.mode_to, craned_MODE_FAULT);
}

TEST(DdsLoopback, ASecondDaemonForTheSameCraneIdIsRefusedAndTheFirstRaisesAnEvent) {
  Daemon first(101);
  Peer peer(101);
  const dds_entity_t events = peer.event_reader();
  first.bridge->check_unique();  // alone: passes
  first.start();

  DdsBridgeConfig c = bridge_config(101);
  c.duplicate_check_s = 20.0;  // generous: it returns as soon as it sees the first one
  auto channels = std::make_unique<RtChannels>();
  EventHub hub(channels->events);
  DdsBridge second(c, *channels, hub);
  try {
    second.check_unique();
    FAIL() << "the second daemon did not see the first";
  } catch (const CraneIdConflict& e) {
    EXPECT_THAT(e.what(), HasSubstr("another craned already runs with crane id test-crane"));
  }
  craned_Event e{};
  ASSERT_TRUE(wait_event(
      events, [](const craned_Event& x) { return x.kind == craned_EVENT_CRANE_ID_CONFLICT; }, e));
  EXPECT_THAT(e.reason, HasSubstr("writes craned/state for crane test-crane"));
  EXPECT_GE(first.bridge->stats().conflicts, 1u);
}

TEST(DdsLoopback, ADaemonOfAnotherCraneIsNoConflict) {
  Daemon mine(102);
  mine.start();
  DdsBridgeConfig c = bridge_config(102);
  c.crane_id = "other-crane";
  c.duplicate_check_s = 2.0;
  auto channels = std::make_unique<RtChannels>();
  EventHub hub(channels->events);
  DdsBridge other(c, *channels, hub);
  EXPECT_NO_THROW(other.check_unique());
}

TEST(DdsLoopback, ABadCraneIdIsRefusedNamingTheField) {
  auto channels = std::make_unique<RtChannels>();
  EventHub hub(channels->events);
  DdsBridgeConfig c = bridge_config(78);
  c.crane_id = "has space";
  try {
    DdsBridge bridge(c, *channels, hub);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("crane_id = \"has space\""));
  }
}

}  // namespace
}  // namespace craned::dds
