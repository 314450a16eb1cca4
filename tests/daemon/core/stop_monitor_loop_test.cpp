// The stop-performance monitor end to end through the control loop (issue
// 13, the daemon's side), on the simulated nonlinear plant in simulated
// time: the loop follows every real braking and queues its StopRecord, the
// monitor's service judges it, persists the history and hands the widened
// region margin back, the loop applies it to its StatePredictor. And the
// state outside the learned envelope as a fault input (docs/safety.md).
// No test sleeps: the loop is stepped, the service polled.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "craned/daemon/control_loop.hpp"
#include "craned/daemon/stop_monitor_service.hpp"
#include "craned/rt/fixed_text.hpp"
#include "fault_matrix.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

using safety::Mode;
using ::testing::HasSubstr;
using testing::LoopRig;
using testing::TempDir;

/// Collects what the service posts.
class Events : public dds::EventPoster {
 public:
  bool post(const dds::EventRecord& e) override {
    std::lock_guard<std::mutex> lock(mutex_);
    events.push_back(e);
    return true;
  }
  int count(dds::EventKind k) const {
    int n = 0;
    for (const auto& e : events) n += e.kind == k ? 1 : 0;
    return n;
  }
  std::vector<dds::EventRecord> events;

 private:
  std::mutex mutex_;
};

/// The shipped state model (the rig's default is the paper's velocity model).
void state_model(YAML::Node& root) {
  root["safe_distance"]["model"] = "state";
  root["safe_distance"]["file"] = testing::source_path("config/safe-distance.yaml");
}

/// No obstacle (the stops are STOP commands), ideal sensors, armed; the
/// simulated drive's force limit `force_limit_n` (the crane file's
/// force_max_n is what the model was learned with): a weaker drive brakes
/// less hard than the model assumes.
std::function<void(YAML::Node&)> open_hall(double force_limit_n) {
  return [force_limit_n](YAML::Node& root) {
    state_model(root);
    testing::make_ideal_sensors(root);
    testing::armed_without_goto(root);
    root["world"]["obstacles"] = YAML::Node(YAML::NodeType::Sequence);
    if (force_limit_n > 0.0) {
      root["drivers"]["trolley_drive"]["parameters"]["force_limit_n"] = force_limit_n;
    }
  };
}

void send(LoopRig& rig, dds::CommandKind kind, std::uint32_t seq, double target = 0.0) {
  dds::CommandRecord c;
  c.kind = kind;
  c.sequence = seq;
  c.target_m = target;
  rt::set_text(c.sender, "operator-7");
  const bool stop = kind == dds::CommandKind::kStop || kind == dds::CommandKind::kEstop;
  ASSERT_TRUE(stop ? rig.channels().stops.try_push(c) : rig.channels().commands.try_push(c));
}

/// GOTO `target`, STOP once the trolley has passed `stop_at` (at cruise),
/// then steps until at rest in IDLE. Returns false if something did not happen.
bool move_and_stop(LoopRig& rig, double target, double stop_at, std::uint32_t& seq) {
  send(rig, dds::CommandKind::kGoto, ++seq, target);
  const double dir = target > rig.truth()(kX) ? 1.0 : -1.0;
  if (!rig.step_until([&](const CycleRecord& r) { return dir * (r.x_m - stop_at) >= 0.0; }, 400))
    return false;
  send(rig, dds::CommandKind::kStop, ++seq);
  rig.step();
  return rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kIdle && r.at_rest; },
                        400);
}

std::string model_sha(LoopRig& rig) {
  return rig.system().safety->model().content_sha256;
}
safety::StatePredictor& predictor(LoopRig& rig) {
  safety::StatePredictor* p = rig.system().safety->state_predictor();
  if (p == nullptr) throw std::logic_error("the test configuration has no state model");
  return *p;
}

// The issue's test: the plant brakes weaker than the model (its drive's
// force limit 60 % of the crane file's), the first stop needs more than
// predicted, the monitor widens that region's margin, the loop applies it,
// and the next stop from the same state is predicted long enough. Then a
// restart applies the persisted margin; a file of another model does not.
TEST(StopMonitorLoop, AWeakerPlantWidensTheMarginAndTheNextStopIsPredictedLongEnough) {
  TempDir dir;
  const std::string file = stop_history_file(dir.path().string());
  LoopRig probe(open_hall(0.0));
  const double force = 0.6 * probe.config().crane.force_max_n;
  LoopRig rig(open_hall(force));
  Events events;
  StopMonitorService service(file, model_sha(rig), predictor(rig).region_count(),
                             rig.loop().stop_channels(), events);
  std::uint32_t seq = 0;

  // 1. Towards +x at cruise, STOP: short.
  ASSERT_TRUE(move_and_stop(rig, 2.8, 1.0, seq));
  EXPECT_EQ(rig.loop().counters().stops_recorded, 1u);
  ASSERT_EQ(service.poll_once(), 1);
  ASSERT_EQ(service.monitor().history().size(), 1u);
  const safety::StopEntry first = service.monitor().history()[0];
  EXPECT_TRUE(first.verdict.short_stop) << "observed " << first.record.observed_reach_m
                                        << " predicted " << first.record.predicted_reach_m;
  EXPECT_GT(first.record.v_mps, 0.25) << "stopped at cruise";
  EXPECT_EQ(events.count(dds::EventKind::kStopReport), 1);
  EXPECT_EQ(events.count(dds::EventKind::kStopShort), 1);
  const int region = first.record.region;
  ASSERT_GE(region, 0);
  EXPECT_GT(service.monitor().region_margins_m()[static_cast<std::size_t>(region)], 0.0);
  // The margin reaches the predictor through the loop (its own thread).
  EXPECT_EQ(predictor(rig).region_margin_m(region), 0.0);
  rig.step();
  EXPECT_EQ(rig.loop().counters().stop_margins_applied, 1u);
  EXPECT_DOUBLE_EQ(predictor(rig).region_margin_m(region),
                   service.monitor().region_margins_m()[static_cast<std::size_t>(region)]);

  // 2. Back towards -x at cruise: the same state in the braking's frame
  // (the region of the mirrored state), STOP: predicted long enough now.
  ASSERT_TRUE(move_and_stop(rig, -0.45, 0.3, seq));
  ASSERT_EQ(service.poll_once(), 1);
  ASSERT_EQ(service.monitor().history().size(), 2u);
  const safety::StopEntry second = service.monitor().history()[1];
  EXPECT_EQ(second.record.region, region);
  EXPECT_NEAR(second.record.v_mps, first.record.v_mps, 0.01);
  EXPECT_FALSE(second.verdict.short_stop) << "observed " << second.record.observed_reach_m
                                          << " predicted " << second.record.predicted_reach_m;
  EXPECT_GE(second.record.predicted_reach_m, second.record.observed_reach_m);
  // The widening is what made it long enough: without it, it would be short.
  EXPECT_LT(second.record.predicted_reach_m - predictor(rig).region_margin_m(region),
            second.record.observed_reach_m);

  // 3. Restart: a new loop and predictor, the persisted margin applied.
  const double widened = predictor(rig).region_margin_m(region);
  {
    LoopRig again(open_hall(force));
    StopMonitorService restarted(file, model_sha(again), predictor(again).region_count(),
                                 again.loop().stop_channels(), events);
    EXPECT_FALSE(restarted.monitor().margins_from_other_model());
    EXPECT_EQ(restarted.monitor().history().size(), 2u);
    EXPECT_EQ(predictor(again).region_margin_m(region), 0.0);
    EXPECT_EQ(restarted.apply_startup_margins(predictor(again)), 1);
    EXPECT_DOUBLE_EQ(predictor(again).region_margin_m(region), widened);
  }
  // 4. The same file read for another model: history kept, margins not applied.
  {
    LoopRig other(open_hall(force));
    StopMonitorService relearned(file, std::string(64, 'f'), predictor(other).region_count(),
                                 other.loop().stop_channels(), events);
    EXPECT_TRUE(relearned.monitor().margins_from_other_model());
    EXPECT_EQ(relearned.monitor().history().size(), 2u);
    EXPECT_EQ(relearned.apply_startup_margins(predictor(other)), 0);
    for (int r = 0; r < predictor(other).region_count(); ++r)
      EXPECT_EQ(predictor(other).region_margin_m(r), 0.0) << r;
  }
}

// The stop time is judged like the reach: the weaker plant (60 % of the
// force) also takes longer to rest than predicted; the monitor widens that
// region's stop-time margin (STOP_LATE), the loop applies it, and the next
// stop from the same state is predicted to take long enough; the zone of
// an approaching obstacle grows with it. On the plant the model was learned
// on, the same stop is neither short nor late.
TEST(StopMonitorLoop, AWeakerPlantsLateStopWidensTheStopTimeMarginAndTheNextIsPredictedLongEnough) {
  TempDir dir;
  const std::string file = stop_history_file(dir.path().string());
  {
    LoopRig nominal(open_hall(0.0));
    Events events;
    StopMonitorService service("", model_sha(nominal), predictor(nominal).region_count(),
                               nominal.loop().stop_channels(), events);
    std::uint32_t seq = 0;
    ASSERT_TRUE(move_and_stop(nominal, 2.8, 1.0, seq));
    ASSERT_EQ(service.poll_once(), 1);
    const safety::StopEntry e = service.monitor().history()[0];
    EXPECT_FALSE(e.verdict.late_stop) << "observed " << e.record.stop_time_s << " s, predicted "
                                      << e.record.predicted_stop_time_s << " s";
    EXPECT_FALSE(e.verdict.short_stop);
    EXPECT_GT(e.record.predicted_stop_time_s, 0.5);
    std::printf("nominal plant: stop time %.3f s, predicted %.3f s\n", e.record.stop_time_s,
                e.record.predicted_stop_time_s);
    EXPECT_EQ(events.count(dds::EventKind::kStopLate), 0);
  }
  LoopRig probe(open_hall(0.0));
  LoopRig rig(open_hall(0.6 * probe.config().crane.force_max_n));
  Events events;
  StopMonitorService service(file, model_sha(rig), predictor(rig).region_count(),
                             rig.loop().stop_channels(), events);
  std::uint32_t seq = 0;
  ASSERT_TRUE(move_and_stop(rig, 2.8, 1.0, seq));
  ASSERT_EQ(service.poll_once(), 1);
  const safety::StopEntry first = service.monitor().history()[0];
  ASSERT_TRUE(first.verdict.late_stop) << "observed " << first.record.stop_time_s
                                       << " s, predicted " << first.record.predicted_stop_time_s;
  const int region = first.record.region;
  const double excess = first.record.stop_time_s - first.record.predicted_stop_time_s;
  EXPECT_DOUBLE_EQ(first.verdict.stop_time_excess_s, excess);
  const double widened =
      service.monitor().region_stop_time_margins_s()[static_cast<std::size_t>(region)];
  EXPECT_DOUBLE_EQ(widened, excess + 0.05);
  ASSERT_EQ(events.count(dds::EventKind::kStopLate), 1);
  for (const auto& e : events.events) {
    if (e.kind == dds::EventKind::kStopLate) {
      EXPECT_DOUBLE_EQ(e.value, excess);
      EXPECT_THAT(e.reason, HasSubstr("stop-time margin widened to"));
    }
    if (e.kind == dds::EventKind::kStopReport) {
      EXPECT_THAT(e.reason, HasSubstr("(predicted "));
    }
  }
  EXPECT_EQ(service.late_stops(), 1u);
  const double before =
      predictor(rig)
          .predict(first.record.v_mps, first.record.theta_rad, first.record.theta_dot_radps)
          .stop_time_s;
  rig.step();
  EXPECT_DOUBLE_EQ(predictor(rig).region_stop_time_margin_s(region), widened);
  EXPECT_DOUBLE_EQ(
      predictor(rig)
          .predict(first.record.v_mps, first.record.theta_rad, first.record.theta_dot_radps)
          .stop_time_s,
      before + widened)
      << "the zone's stop time (x closing speed) grows by the margin";

  // The same state towards -x: predicted to take long enough now.
  ASSERT_TRUE(move_and_stop(rig, -0.45, 0.3, seq));
  ASSERT_EQ(service.poll_once(), 1);
  const safety::StopEntry second = service.monitor().history()[1];
  EXPECT_EQ(second.record.region, region);
  EXPECT_FALSE(second.verdict.late_stop) << "observed " << second.record.stop_time_s
                                         << " s, predicted " << second.record.predicted_stop_time_s;
  EXPECT_LT(second.record.predicted_stop_time_s - widened, second.record.stop_time_s)
      << "without the widening it would be late";
  std::printf(
      "60 %% force: stop time %.3f s, predicted %.3f s; after widening by %.3f s: %.3f s, "
      "predicted %.3f s\n",
      first.record.stop_time_s, first.record.predicted_stop_time_s, widened,
      second.record.stop_time_s, second.record.predicted_stop_time_s);

  // Persisted and re-applied at a restart; reset with the reach margins.
  const safety::StopHistory h = safety::read_stop_history(file);
  EXPECT_DOUBLE_EQ(h.region_stop_time_margin_s[static_cast<std::size_t>(region)], widened);
  EXPECT_TRUE(h.stops[0].verdict.late_stop);
  LoopRig again(open_hall(0.0));
  StopMonitorService restarted(file, model_sha(again), predictor(again).region_count(),
                               again.loop().stop_channels(), events);
  EXPECT_GE(restarted.apply_startup_margins(predictor(again)), 1);
  EXPECT_DOUBLE_EQ(predictor(again).region_stop_time_margin_s(region), widened);
  predictor(again).reset_region_margins();
  EXPECT_EQ(predictor(again).region_stop_time_margin_s(region), 0.0);
}

// The history cannot be written (a directory where its temporary file goes:
// as a read-only or full disk fails the same call, and stops root too):
// the stop is judged all the same, an EVENT_STOP_HISTORY_ERROR names the
// file and says the margins in effect are the monitor's in memory, the
// widened margin reaches the loop, which never waited; the next write that
// succeeds brings the file up to date (an INFO says so).
TEST(StopMonitorLoop, AHistoryThatCannotBeWrittenIsReportedAndTheWidenedMarginStillApplies) {
  TempDir dir;
  const std::string file = stop_history_file(dir.path().string());
  LoopRig probe(open_hall(0.0));
  LoopRig rig(open_hall(0.6 * probe.config().crane.force_max_n));
  Events events;
  StopMonitorService service(file, model_sha(rig), predictor(rig).region_count(),
                             rig.loop().stop_channels(), events);
  const std::string blocked = safety::stop_history_temp_file(file) + "/blocked";
  std::filesystem::create_directories(blocked);
  std::uint32_t seq = 0;
  ASSERT_TRUE(move_and_stop(rig, 2.8, 1.0, seq));
  ASSERT_EQ(service.poll_once(), 1);
  EXPECT_EQ(service.history_errors(), 1u);
  EXPECT_FALSE(std::filesystem::exists(file));
  ASSERT_EQ(events.count(dds::EventKind::kStopHistoryError), 1);
  for (const auto& e : events.events) {
    if (e.kind != dds::EventKind::kStopHistoryError) continue;
    EXPECT_THAT(e.reason, HasSubstr("not written, margins in effect from memory"));
    EXPECT_THAT(e.reason, HasSubstr("stop-history.json.tmp: cannot be created"));
  }
  EXPECT_EQ(events.count(dds::EventKind::kStopReport), 1);
  ASSERT_EQ(events.count(dds::EventKind::kStopShort), 1);
  const int region = service.monitor().history().back().record.region;
  const double widened = service.monitor().region_margins_m()[static_cast<std::size_t>(region)];
  EXPECT_GT(widened, 0.0);
  rig.step();
  EXPECT_DOUBLE_EQ(predictor(rig).region_margin_m(region), widened) << "in effect";
  EXPECT_EQ(rig.records().back().mode, Mode::kIdle) << "the loop runs on";

  std::filesystem::remove_all(safety::stop_history_temp_file(file));
  ASSERT_TRUE(move_and_stop(rig, -0.45, 0.3, seq));
  ASSERT_EQ(service.poll_once(), 1);
  EXPECT_EQ(service.history_errors(), 1u);
  const safety::StopHistory h = safety::read_stop_history(file);
  EXPECT_EQ(h.stops.size(), 2u) << "both stops on disk";
  EXPECT_DOUBLE_EQ(h.region_margin_m[static_cast<std::size_t>(region)], widened);
  bool again = false;
  for (const auto& e : events.events)
    again = again || (e.kind == dds::EventKind::kInfo &&
                      std::string(e.reason).find("written again") != std::string::npos);
  EXPECT_TRUE(again);
}

TEST(StopMonitorLoop, ACorruptHistoryIsAStartUpErrorNamingTheFileAndField) {
  TempDir dir;
  const std::string file = stop_history_file(dir.path().string());
  LoopRig rig(open_hall(0.0));
  Events events;
  std::ofstream(file) << R"({"format": 1, "model_sha256": "x", "region_margin_m": "oops"})";
  try {
    StopMonitorService service(file, model_sha(rig), predictor(rig).region_count(),
                               rig.loop().stop_channels(), events);
    FAIL() << "a corrupt history was accepted";
  } catch (const std::exception& e) {
    EXPECT_THAT(e.what(), HasSubstr(file));
    EXPECT_THAT(e.what(), HasSubstr("region_margin_m"));
  }
  // A state directory that does not exist: named too.
  EXPECT_THROW(
      StopMonitorService(stop_history_file(dir.file("missing")), model_sha(rig),
                         predictor(rig).region_count(), rig.loop().stop_channels(), events),
      std::runtime_error);
}

// A full queue never blocks the cycle: the record is dropped, counted by
// the loop and reported by the service (an event, items_lost()).
TEST(StopMonitorLoop, AFullQueueDropsTheRecordCountedAndReported) {
  LoopRig rig(open_hall(0.0));
  Events events;
  StopChannels& ch = rig.loop().stop_channels();
  StopMonitorService service("", model_sha(rig), predictor(rig).region_count(), ch, events);
  // The queue filled (as if the monitor thread had stalled).
  StopItem filler;
  filler.record.region = 0;
  while (ch.items.try_push(filler)) {
  }
  std::uint32_t seq = 0;
  ASSERT_TRUE(move_and_stop(rig, 2.8, 1.0, seq));
  EXPECT_EQ(rig.loop().counters().stops_dropped, 1u);
  EXPECT_EQ(rig.loop().counters().stops_recorded, 0u);
  service.poll_once();
  EXPECT_EQ(service.items_lost(), 1u);
  bool reported = false;
  for (const auto& e : events.events)
    reported = reported || (e.kind == dds::EventKind::kInfo &&
                            std::string(e.reason).find("lost") != std::string::npos);
  EXPECT_TRUE(reported);
}

// A braking that ends in the drive's own quick stop is not judged (the
// braking controller did not stop the crane): abandoned and counted.
TEST(StopMonitorLoop, ABrakingEndedByAQuickStopIsAbandonedNotJudged) {
  LoopRig rig(open_hall(0.0));
  std::uint32_t seq = 0;
  send(rig, dds::CommandKind::kGoto, ++seq, 2.8);
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.x_m >= 1.0; }, 400));
  send(rig, dds::CommandKind::kStop, ++seq);
  rig.step();
  rig.step();
  ASSERT_EQ(rig.records().back().mode, Mode::kBraking);
  rig.encoder().inject_fault(drivers::sim::SensorFault::kStale);  // estimate invalid: quick stop
  for (int i = 0; i < 200; ++i) rig.step();
  EXPECT_GE(rig.loop().counters().drive_quick_stops, 1u);
  EXPECT_EQ(rig.loop().counters().stops_abandoned, 1u);
  EXPECT_EQ(rig.loop().counters().stops_recorded, 0u);
}

// ------------------------------------------------- outside the envelope

// A state outside the learned envelope while a braking decision may rest on
// the prediction (IDLE here: a payload swinging wider than the model's box)
// is a fault input: FAULT latched, the braking controller brings it to
// rest, the event names the bound and the value; a RESET at rest re-arms.
TEST(StopMonitorLoop, AStateOutsideTheEnvelopeFaultsAndBrakesToRest) {
  LoopRig probe(open_hall(0.0));
  const double theta_box = predictor(probe).envelope().theta_rad;
  const double theta0 = 1.5 * theta_box;
  LoopRig rig([&](YAML::Node& root) {
    open_hall(0.0)(root);
    root["world"]["initial_state"]["theta_rad"] = theta0;
  });
  ASSERT_TRUE(rig.step_until(
      [](const CycleRecord& r) { return (r.fault_flags & kFaultOutsideEnvelope) != 0; }, 10));
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kFault; }, 2));
  const dds::EventRecord* fault = nullptr;
  for (const auto& e : rig.events()) {
    if (e.kind == dds::EventKind::kFault &&
        std::string(e.reason).find("outside the learned envelope") != std::string::npos)
      fault = &e;
  }
  ASSERT_NE(fault, nullptr);
  EXPECT_THAT(fault->reason, HasSubstr("|theta| = "));
  EXPECT_GT(fault->value, theta_box);
  EXPECT_EQ(rig.loop().counters().drive_quick_stops, 0u) << "a controlled stop, no quick stop";
  // Its braking was decided outside the box: no bound was predicted, so the
  // stop monitor does not judge it.
  EXPECT_EQ(rig.loop().counters().stops_abandoned, 1u);
  EXPECT_EQ(rig.loop().counters().stops_recorded, 0u);
  // The braking controller damps it to rest; the flag clears inside the box.
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.at_rest; }, 600));
  EXPECT_EQ(rig.records().back().mode, Mode::kFault) << "latched until RESET";
  EXPECT_EQ(rig.records().back().fault_flags & kFaultOutsideEnvelope, 0u);
  EXPECT_EQ(rig.loop().counters().faults_raised[11], 1u);
  std::uint32_t seq = 0;
  send(rig, dds::CommandKind::kReset, ++seq);
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kIdle; }, 3));
  record_fault_row("state outside the learned envelope",
                   "estimate beyond the model's box (|v|, |theta| or |sqrt(l/g) theta_dot|) in "
                   "IDLE, MOVING or HOLDING; event names the bound and the value",
                   "FAULT latched; braking controller to rest (stop category 1)",
                   "FAULT at rest until RESET",
                   "StopMonitorLoop.AStateOutsideTheEnvelopeFaultsAndBrakesToRest");
}

// Normal operation stays inside: the demo's move to the person, braking
// and holding raise no envelope fault (the braking itself leaves the box on
// the way and is not checked: its reach was bounded at the decision).
TEST(StopMonitorLoop, TheDemoScenarioStaysInsideTheEnvelope) {
  LoopRig rig([](YAML::Node& root) {
    state_model(root);
    testing::make_ideal_sensors(root);
  });
  for (int i = 0; i < 400; ++i) rig.step();
  EXPECT_EQ(rig.loop().counters().faults_raised[11], 0u);
  bool braked = false;
  for (const auto& r : rig.records()) braked = braked || r.mode == Mode::kBraking;
  EXPECT_TRUE(braked);
  EXPECT_EQ(rig.records().back().mode, Mode::kHolding);
}

}  // namespace
}  // namespace craned::daemon

namespace craned::daemon {
namespace {

const dds::EventRecord* verdict_of(const LoopRig& rig, std::uint32_t seq) {
  const dds::EventRecord* found = nullptr;
  for (const dds::EventRecord& e : rig.events()) {
    if ((e.kind == dds::EventKind::kCommandApplied || e.kind == dds::EventKind::kCommandRefused) &&
        e.command_sequence == seq)
      found = &e;
  }
  return found;
}

// RESET_STOP_MARGINS through the loop's command path (the validator and the
// DDS bridge pass it like RESET): refused while moving with the reason,
// applied at rest; the reset is logged in the history with its sender, and
// a margin the monitor judged before the reset does not widen again.
TEST(StopMonitorLoop, ResetStopMarginsIsRefusedWhileMovingAppliedAtRestAndLogged) {
  TempDir dir;
  const std::string file = stop_history_file(dir.path().string());
  LoopRig rig(open_hall(0.0));
  Events events;
  StopMonitorService service(file, model_sha(rig), predictor(rig).region_count(),
                             rig.loop().stop_channels(), events);
  ASSERT_TRUE(predictor(rig).widen_region(2, 0.01));
  std::uint32_t seq = 0;
  send(rig, dds::CommandKind::kGoto, ++seq, 2.0);
  for (int i = 0; i < 20; ++i) rig.step();
  send(rig, dds::CommandKind::kResetStopMargins, ++seq);
  rig.step();
  const dds::EventRecord* refused = verdict_of(rig, seq);
  ASSERT_NE(refused, nullptr);
  EXPECT_EQ(refused->kind, dds::EventKind::kCommandRefused);
  EXPECT_THAT(refused->reason, HasSubstr("RESET_STOP_MARGINS refused: not at rest (mode MOVING"));
  EXPECT_DOUBLE_EQ(predictor(rig).region_margin_m(2), 0.01);

  ASSERT_TRUE(
      rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kIdle && r.at_rest; }, 600));
  // A margin judged before the reset, still in the queue when it acts.
  ASSERT_TRUE(rig.loop().stop_channels().margins.try_push({4, 0.02, 0}));
  send(rig, dds::CommandKind::kResetStopMargins, ++seq);
  rig.step();
  const dds::EventRecord* applied = verdict_of(rig, seq);
  ASSERT_NE(applied, nullptr);
  EXPECT_EQ(applied->kind, dds::EventKind::kCommandApplied) << applied->reason;
  EXPECT_EQ(predictor(rig).region_margin_m(2), 0.0);
  // The stale margin was applied before the reset in that cycle, then reset;
  // one sent after with the old generation is ignored.
  EXPECT_EQ(predictor(rig).region_margin_m(4), 0.0);
  ASSERT_TRUE(rig.loop().stop_channels().margins.try_push({4, 0.02, 0}));
  rig.step();
  EXPECT_EQ(predictor(rig).region_margin_m(4), 0.0);
  EXPECT_EQ(rig.loop().counters().stop_margins_resets, 1u);

  service.poll_once();
  ASSERT_EQ(service.monitor().resets().size(), 1u);
  EXPECT_EQ(service.monitor().resets()[0].by, "operator-7");
  const safety::StopHistory h = safety::read_stop_history(file);
  ASSERT_EQ(h.resets.size(), 1u);
  EXPECT_EQ(h.resets[0].by, "operator-7");
  EXPECT_FALSE(h.resets[0].wall_time.empty());
  bool logged = false;
  for (const auto& e : events.events)
    logged = logged || (e.kind == dds::EventKind::kInfo &&
                        std::string(e.reason).find("reset") != std::string::npos &&
                        std::string(e.reason).find("operator-7") != std::string::npos);
  EXPECT_TRUE(logged);
}

}  // namespace
}  // namespace craned::daemon
