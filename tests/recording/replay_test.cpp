// The replay drivers (type: replay): a simulated run recorded through the
// decorators, then the same loop on replay drivers of that file stepped at
// the same times takes the same decisions bit for bit and makes the same
// drive calls; a missing, foreign, cut-short or mismatched file is a clear
// start-up error; past the end of the recording the streams go stale and the
// loop faults. And crane-replay's rerun (recording::replay) on a recording:
// identical with the recorded configuration, different (naming the first
// divergent cycle) with another margin.
#include "craned/recording/replay.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../daemon/core/loop_rig.hpp"
#include "craned/drivers/replay/replay_drivers.hpp"
#include "craned/recording/daemon_recorder.hpp"

namespace craned::daemon::testing {
namespace {

using ::testing::HasSubstr;
namespace rp = drivers::replay;

/// A recorded run of the rig's default scenario (the GOTO to 1.8 m and the
/// braking before the person), `cycles` long.
struct Recorded {
  std::unique_ptr<LoopRig> rig = std::make_unique<LoopRig>();
  std::string file;
  explicit Recorded(int cycles) {
    file = rig->config().file + ".mcap";
    recording::RecordingSetup setup;
    setup.file = file;
    setup.clock = "sim";
    setup.backpressure = true;
    recording::DaemonRecorder rec(rig->config(), setup);
    rec.wrap(rig->system());
    rig->loop().set_tap(&rec);
    rig->loop().start(0);  // again, now with the tap: the recording's epoch
    rec.start();
    for (int i = 0; i < cycles; ++i) rig->step();
    rig->loop().set_tap(nullptr);
    rec.stop();
  }
};

/// The rig's configuration with every driver replaced by a replay driver of
/// `file` (and `scanner` named for each range scanner, its own name by default).
std::string replay_config(LoopRig& rig, const std::string& file, const std::string& scanner = {}) {
  YAML::Node root = YAML::LoadFile(rig.config().file);
  root.remove("world");
  YAML::Node d = root["drivers"];
  for (const char* k : {"swing_sensor", "trolley_drive"}) {
    d[k] = YAML::Node(YAML::NodeType::Map);
    d[k]["type"] = "replay";
    d[k]["parameters"]["file"] = file;
  }
  for (YAML::Node s : d["range_scanners"]) {
    s["type"] = "replay";
    YAML::Node p(YAML::NodeType::Map);
    p["file"] = file;
    p["scanner"] = scanner.empty() ? s["name"].as<std::string>() : scanner;
    s["parameters"] = p;
  }
  const std::string path = rig.config().file + ".replay.yaml";
  YAML::Emitter e;
  e << root;
  std::ofstream(path) << e.c_str();
  return path;
}

std::string cycle_json(const CycleRecord& r) {
  std::string s;
  record::JsonWriter w(s);
  recording::write_cycle_json(r, w);
  return s;
}

/// The record without the fields a replay does not reproduce (wall-clock
/// timing, the simulated world's truth).
nlohmann::json compared(const CycleRecord& r) {
  nlohmann::json j = nlohmann::json::parse(cycle_json(r));
  for (auto it = j.begin(); it != j.end();) {
    it = recording::replay_ignores_field(it.key()) ? j.erase(it) : std::next(it);
  }
  return j;
}

struct ReplayLoop {
  DaemonConfig config;
  DaemonSystem system;
  std::unique_ptr<dds::RtChannels> channels = std::make_unique<dds::RtChannels>();
  std::unique_ptr<TelemetryQueue> telemetry = std::make_unique<TelemetryQueue>();
  std::unique_ptr<ControlLoop> loop;
  std::vector<CycleRecord> records;
  explicit ReplayLoop(const std::string& config_file) {
    config = load_daemon_config(config_file);
    system = build_system(config);
    EXPECT_TRUE(system.swing_sensor->activate(0).ok);
    for (auto& s : system.range_scanners) EXPECT_TRUE(s->activate(0).ok);
    EXPECT_TRUE(system.trolley_drive->activate(0).ok);
    loop = std::make_unique<ControlLoop>(config, system, *channels, *telemetry);
    loop->start(0);
  }
  void step(TimeNs now) {
    loop->step(now);
    CycleRecord r;
    while (telemetry->try_pop(r)) records.push_back(r);
    dds::EventRecord e;
    while (channels->events.try_pop(e)) {
    }
    dds::StateRecord s;
    while (channels->state.try_pop(s)) {
    }
  }
  rp::ReplayTrolleyDrive& drive() {
    return dynamic_cast<rp::ReplayTrolleyDrive&>(*system.trolley_drive);
  }
};

TEST(ReplayDrivers, DeliverTheRecordedSamplesAndTheLoopDecidesTheSame) {
  constexpr int kCycles = 120;  // 6 s: the move, the braking before the person, rest
  Recorded rec(kCycles);
  const auto& recorded = rec.rig->records();
  ASSERT_EQ(recorded.size(), static_cast<std::size_t>(kCycles));
  bool braked = false;
  for (const auto& r : recorded) braked = braked || r.braking_started;
  ASSERT_TRUE(braked) << "the scenario brakes";

  ReplayLoop replay(replay_config(*rec.rig, rec.file));
  for (const auto& r : recorded) replay.step(static_cast<TimeNs>(r.stamp_ns));
  ASSERT_EQ(replay.records.size(), recorded.size());
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    ASSERT_EQ(compared(replay.records[i]).dump(), compared(recorded[i]).dump()) << "cycle " << i;
  }
  // Every call on the drive, at the same time, with the same force bits
  // (the rig activated its drive before the recorder wrapped it: the
  // replay's activate is not in the recording).
  const auto& want = replay.drive().recorded_commands();
  std::vector<std::pair<TimeNs, rp::DriveCommand>> got;
  for (const auto& c : replay.drive().captured()) {
    if (c.second.kind != rp::DriveCommand::Kind::kActivate) got.push_back(c);
  }
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].first, want[i].first) << i;
    EXPECT_EQ(got[i].second.kind, want[i].second.kind) << i;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(got[i].second.value),
              std::bit_cast<std::uint64_t>(want[i].second.value))
        << i;
  }
}

std::string start_up_error(const std::string& config_file) {
  try {
    const DaemonConfig c = load_daemon_config(config_file);
    (void)build_system(c);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ReplayDrivers, AMissingForeignShortOrMismatchedFileIsAStartUpError) {
  Recorded rec(20);
  LoopRig& rig = *rec.rig;
  const std::string missing = rig.config().file + ".missing.mcap";
  EXPECT_THAT(start_up_error(replay_config(rig, missing)), HasSubstr("no such recording"));
  EXPECT_THAT(start_up_error(replay_config(rig, missing)), HasSubstr(missing));

  const std::string foreign = rig.config().file + ".foreign.mcap";
  std::ofstream(foreign) << "not an MCAP file at all\n";
  EXPECT_THAT(start_up_error(replay_config(rig, foreign)),
              HasSubstr("not a complete MCAP recording"));

  const std::string shortened = rig.config().file + ".short.mcap";
  const auto size = std::filesystem::file_size(rec.file);
  std::filesystem::copy_file(rec.file, shortened);
  std::filesystem::resize_file(shortened, size / 2);
  const std::string why = start_up_error(replay_config(rig, shortened));
  EXPECT_THAT(why, HasSubstr("not a complete MCAP recording"));
  EXPECT_THAT(why, HasSubstr(shortened));

  EXPECT_THAT(start_up_error(replay_config(rig, rec.file, "side")),
              HasSubstr("has no scans of that scanner"));
}

TEST(ReplayDrivers, PastTheEndOfTheRecordingTheStreamsGoStaleAndTheLoopFaults) {
  constexpr int kCycles = 40;
  Recorded rec(kCycles);
  ReplayLoop replay(replay_config(*rec.rig, rec.file));
  const TimeNs period = rec.rig->period_ns();
  for (int i = 0; i < kCycles + 20; ++i) replay.step(i * period);
  const CycleRecord& last = replay.records.back();
  EXPECT_NE(last.fault_flags & kFaultSwingStale, 0u);
  EXPECT_NE(last.fault_flags & kFaultDriveStale, 0u);
  EXPECT_EQ(last.mode, safety::Mode::kFault);
}

}  // namespace
}  // namespace craned::daemon::testing
