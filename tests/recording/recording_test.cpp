// The daemon's recording without the executable: the strict record:
// section, the decorators and the loop's tap on the simulated loop (every
// read recorded, read back bit for bit), and a full queue that drops and
// counts while the loop runs exactly as without a recorder.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>

#include "../daemon/core/loop_rig.hpp"
#include "craned/drivers/replay/recorded_samples.hpp"
#include "craned/record/mcap.hpp"
#include "craned/recording/daemon_recorder.hpp"

namespace craned::daemon::testing {
namespace {

using ::testing::HasSubstr;
namespace rp = drivers::replay;

std::string record_error(const std::function<void(YAML::Node&)>& edit) {
  ConfigFixture f;
  YAML::Node r(YAML::NodeType::Map);
  r["enabled"] = true;
  r["folder"] = f.dir().file("recordings");
  edit(r);
  f.root()["record"] = r;
  try {
    (void)f.load();
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(RecordConfig, AbsentIsOffAndAValidSectionIsRead) {
  ConfigFixture f;
  EXPECT_FALSE(f.load().record.enabled);
  f.root()["record"]["enabled"] = true;
  f.root()["record"]["folder"] = f.dir().file("recordings");
  f.root()["record"]["max_file_bytes"] = 2 << 20;
  f.root()["record"]["max_files"] = 3;
  f.root()["record"]["max_total_bytes"] = 8 << 20;
  f.root()["record"]["compression"] = "none";
  const DaemonConfig c = f.load();
  EXPECT_TRUE(c.record.enabled);
  EXPECT_EQ(c.record.folder, f.dir().file("recordings"));
  EXPECT_EQ(c.record.max_file_bytes, 2u << 20);
  EXPECT_EQ(c.record.max_files, 3u);
  EXPECT_EQ(c.record.max_total_bytes, 8u << 20);
  EXPECT_FALSE(c.record.zstd);
}

TEST(RecordConfig, BadSectionsNameTheFieldAndTheValue) {
  EXPECT_THAT(record_error([](YAML::Node& r) { r["rotate"] = 1; }), HasSubstr("record.rotate"));
  EXPECT_THAT(record_error([](YAML::Node& r) { r.remove("folder"); }), HasSubstr("record.folder"));
  EXPECT_THAT(record_error([](YAML::Node& r) { r["folder"] = ""; }), HasSubstr("record.folder"));
  EXPECT_THAT(record_error([](YAML::Node& r) { r["max_file_bytes"] = 1000; }),
              HasSubstr("record.max_file_bytes"));
  EXPECT_THAT(record_error([](YAML::Node& r) { r["max_file_bytes"] = 1000; }), HasSubstr("1000"));
  EXPECT_THAT(record_error([](YAML::Node& r) { r["max_files"] = -1; }),
              HasSubstr("record.max_files"));
  EXPECT_THAT(record_error([](YAML::Node& r) { r["compression"] = "lz4"; }), HasSubstr("lz4"));
  EXPECT_THAT(record_error([](YAML::Node& r) { r["compression"] = "lz4"; }),
              HasSubstr("record.compression"));
  EXPECT_THAT(record_error([](YAML::Node& r) {
                r["max_file_bytes"] = 4 << 20;
                r["max_total_bytes"] = 2 << 20;
              }),
              HasSubstr("record.max_total_bytes"));
  EXPECT_THAT(record_error([](YAML::Node& r) { r["enabled"] = "yes please"; }),
              HasSubstr("record.enabled"));
}

/// Every message of a file by topic, as (log time, JSON).
std::map<std::string, std::vector<std::pair<std::uint64_t, std::string>>> messages(
    const std::string& file) {
  std::map<std::string, std::vector<std::pair<std::uint64_t, std::string>>> out;
  const auto r = record::mcap::McapReader::open(file);
  r.validate();
  r.for_each_message([&](const record::mcap::MessageView& m) {
    out[m.channel->topic].emplace_back(
        m.log_time, std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size()));
  });
  return out;
}

TEST(DaemonRecorder, RecordsEveryReadAndCallAtTheDriverInterfaceBitForBit) {
  LoopRig rig;
  const std::string file = rig.config().file + ".mcap";
  recording::RecordingSetup setup;
  setup.file = file;
  setup.clock = "sim";
  setup.backpressure = true;
  auto rec = std::make_unique<recording::DaemonRecorder>(rig.config(), setup);
  rec->wrap(rig.system());
  rig.loop().set_tap(rec.get());
  rec->start();
  // What the loop gets from the drivers, seen by a second decorator level:
  // the recorded messages must be exactly these.
  constexpr int kCycles = 60;
  for (int i = 0; i < kCycles; ++i) rig.step();
  rec->stop();
  EXPECT_EQ(rec->stats().dropped, 0u);
  const auto by_topic = messages(file);
  ASSERT_EQ(by_topic.at(std::string(rp::kSwingTopic)).size(), static_cast<std::size_t>(kCycles));
  ASSERT_EQ(by_topic.at(std::string(rp::kDriveFeedbackTopic)).size(),
            static_cast<std::size_t>(kCycles));
  ASSERT_EQ(by_topic.at(recording::kCycleTopic).size(), static_cast<std::size_t>(kCycles));
  const auto& scans = by_topic.at(rp::scan_topic("front"));
  EXPECT_GE(scans.size(), 10u);
  EXPECT_LE(scans.size(), static_cast<std::size_t>(kCycles));
  // Each sample reads back to the same struct and writes the same text again.
  for (const auto& [t, json] : by_topic.at(std::string(rp::kSwingTopic))) {
    std::string again;
    record::JsonWriter w(again);
    rp::write_json(rp::read_swing(nlohmann::json::parse(json)), w);
    EXPECT_EQ(again, json);
  }
  for (const auto& [t, json] : by_topic.at(std::string(rp::kDriveFeedbackTopic))) {
    std::string again;
    record::JsonWriter w(again);
    rp::write_json(rp::read_drive_feedback(nlohmann::json::parse(json)), w);
    EXPECT_EQ(again, json);
  }
  for (const auto& [t, json] : scans) {
    const nlohmann::json j = nlohmann::json::parse(json);
    rp::ScanSample s;
    s.scan = rp::read_scan(j);
    s.mount = *rig.config().drivers.range_scanners[0].mount;
    std::string again;
    record::JsonWriter w(again);
    rp::write_json(s, w);
    EXPECT_EQ(again, json);
    EXPECT_TRUE(j.contains("timestamp") && j.contains("pose") && j.contains("ranges"));
  }
  // The cycle records: every field of the table, the loop's records.
  ASSERT_EQ(rig.records().size(), static_cast<std::size_t>(kCycles));
  for (std::size_t i = 0; i < rig.records().size(); ++i) {
    std::string expected;
    record::JsonWriter w(expected);
    recording::write_cycle_json(rig.records()[i], w);
    EXPECT_EQ(by_topic.at(recording::kCycleTopic)[i].second, expected);
    EXPECT_EQ(by_topic.at(recording::kCycleTopic)[i].first, rig.records()[i].stamp_ns);
    EXPECT_EQ(nlohmann::json::parse(expected).size(), records::kCycleFieldCount);
  }
  // The demo's GOTO moves the trolley: a force was commanded and recorded.
  bool force = false;
  for (const auto& [t, json] : by_topic.at(std::string(rp::kDriveCommandTopic))) {
    force = force || rp::read_drive_command(nlohmann::json::parse(json)).kind ==
                         rp::DriveCommand::Kind::kForce;
  }
  EXPECT_TRUE(force);
  EXPECT_GE(by_topic.at(recording::kEventTopic).size(), 1u);
}

TEST(DaemonRecorder, AFullQueueDropsAndCountsAndTheLoopRunsAsWithout) {
  LoopRig plain;
  LoopRig taped;
  recording::RecordingSetup setup;
  setup.file = taped.config().file + ".mcap";
  setup.clock = "sim";
  setup.backpressure = false;  // as in real time: never wait
  // Never started: nothing drains the queues, each fills and then drops.
  recording::DaemonRecorder rec(taped.config(), setup);
  rec.wrap(taped.system());
  taped.loop().set_tap(&rec);
  constexpr int kCycles = 400;
  for (int i = 0; i < kCycles; ++i) {
    plain.step();
    taped.step();
  }
  const recording::RecordingStats s = rec.stats();
  std::map<std::string, std::uint64_t> dropped(s.dropped_by_topic.begin(),
                                               s.dropped_by_topic.end());
  EXPECT_EQ(dropped[recording::kCycleTopic], static_cast<std::uint64_t>(kCycles - 256));
  EXPECT_EQ(dropped[std::string(rp::kSwingTopic)], static_cast<std::uint64_t>(kCycles - 256));
  EXPECT_GT(s.dropped, 0u);
  ASSERT_EQ(plain.records().size(), taped.records().size());
  for (std::size_t i = 0; i < plain.records().size(); ++i) {
    CycleRecord a = plain.records()[i], b = taped.records()[i];
    a.latency_us = b.latency_us = 0.0;  // wall-clock timing
    a.exec_us = b.exec_us = 0.0;
    a.solve_us = b.solve_us = 0.0;
    a.command_us = b.command_us = 0.0;
    std::string ja, jb;
    record::JsonWriter wa(ja), wb(jb);
    recording::write_cycle_json(a, wa);
    recording::write_cycle_json(b, wb);
    ASSERT_EQ(ja, jb) << "cycle " << i;
  }
  EXPECT_EQ(plain.loop().counters().cycles, taped.loop().counters().cycles);
}

}  // namespace
}  // namespace craned::daemon::testing
