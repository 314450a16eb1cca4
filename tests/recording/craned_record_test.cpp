// craned --record end to end: the default (simulated) configuration run for
// a few seconds in simulated time, the file read back with craned's reader:
// channels and schemas, one cycle record per cycle of the run (the summary's
// count), the samples per stream, the metadata and the attachments with
// their digests, no drop. A bad --record path is refused before anything
// starts.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "craned/drivers/replay/recorded_samples.hpp"
#include "craned/record/mcap.hpp"
#include "craned/recording/daemon_recorder.hpp"
#include "craned/safety/offline/learned_model_io.hpp"

namespace {

namespace fs = std::filesystem;
namespace rp = craned::drivers::replay;
namespace rc = craned::recording;
using craned::record::mcap::McapReader;
using ::testing::HasSubstr;

const std::string kCraned = std::string(CRANED_BINARY_DIR) + "/bin/craned";
const std::string kConfig = std::string(CRANED_SOURCE_DIR) + "/config/craned.yaml";

int run(const std::string& args, std::string* output = nullptr) {
  const std::string cmd = "timeout 120 " + kCraned + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  std::string out;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = pclose(p);
  if (output != nullptr) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string work_dir(const std::string& name) {
  const std::string d = std::string(CRANED_BINARY_DIR) + "/tests/recording/" + name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(CranedRecord, ASimulatedRunIsRecordedCompletely) {
  const std::string dir = work_dir("sim_run");
  const std::string file = dir + "/run.mcap", summary = dir + "/run.json";
  std::string out;
  ASSERT_EQ(run("--config " + kConfig + " --clock sim --duration 4 --no-dds --record " + file +
                    " --summary " + summary,
                &out),
            0)
      << out;
  const nlohmann::json s = nlohmann::json::parse(read_text(summary));
  const auto cycles = s.at("cycles").get<std::uint64_t>();
  ASSERT_GT(cycles, 70u);
  const nlohmann::json& rec = s.at("record");
  EXPECT_EQ(rec.at("messages_dropped").get<std::uint64_t>(), 0u);
  EXPECT_EQ(rec.at("file").get<std::string>(), file);
  EXPECT_TRUE(rec.at("error").is_null());

  const McapReader r = McapReader::open(file);
  r.validate();
  std::map<std::string, std::string> schema_of;
  for (const auto& [id, ch] : r.channels()) schema_of[ch.topic] = r.schemas().at(ch.schema_id).name;
  const std::map<std::string, std::string> expected = {
      {std::string(rp::kSwingTopic), "craned.SwingSample"},
      {rp::scan_topic("front"), "foxglove.LaserScan"},
      {rp::scan_topic("rear"), "foxglove.LaserScan"},
      {std::string(rp::kDriveFeedbackTopic), "craned.DriveFeedback"},
      {std::string(rp::kDriveCommandTopic), "craned.DriveCommand"},
      {rc::kDdsCommandTopic, "craned.Command"},
      {rc::kEventTopic, "craned.Event"},
      {rc::kCycleTopic, "craned.CycleRecord"},
      {rc::kLoopTopic, "craned.LoopMark"},
      {rc::kStopMarginTopic, "craned.StopMargin"}};
  EXPECT_EQ(schema_of, expected);

  std::map<std::string, std::uint64_t> count;
  std::uint64_t total = 0;
  std::vector<std::string> loop_marks;
  r.for_each_message([&](const craned::record::mcap::MessageView& m) {
    ++count[m.channel->topic];
    ++total;
    if (m.channel->topic == rc::kLoopTopic) {
      loop_marks.push_back(
          nlohmann::json::parse(
              std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size()))
              .at("kind"));
    }
  });
  EXPECT_EQ(count[rc::kCycleTopic], cycles) << "one cycle record per cycle of the run";
  EXPECT_EQ(count[std::string(rp::kSwingTopic)], cycles) << "one swing read per cycle";
  EXPECT_EQ(count[std::string(rp::kDriveFeedbackTopic)], cycles) << "one drive read per cycle";
  // 25 Hz scanners read by a 20 Hz loop: each cycle sees a new scan.
  EXPECT_GE(count[rp::scan_topic("front")], cycles - 2);
  EXPECT_GE(count[rp::scan_topic("rear")], cycles - 2);
  // activate, every cycle's force, deactivate.
  EXPECT_GE(count[std::string(rp::kDriveCommandTopic)], cycles);
  EXPECT_GE(count[rc::kEventTopic], 2u) << "the GOTO's verdict-free mode changes at least";
  EXPECT_EQ(loop_marks, (std::vector<std::string>{"start", "shutdown"}));
  EXPECT_EQ(rec.at("messages_written").get<std::uint64_t>(), total);

  // Metadata: version, build, the three files' paths and digests.
  std::map<std::string, std::string> meta;
  for (const auto& mi : r.metadata_indexes()) {
    if (mi.name == "craned.recording") meta = r.read_metadata(mi).metadata;
  }
  const std::string config_text = read_text(kConfig);
  const std::string crane_text = read_text(std::string(CRANED_SOURCE_DIR) + "/config/crane.yaml");
  const std::string model_text =
      read_text(std::string(CRANED_SOURCE_DIR) + "/config/safe-distance.yaml");
  EXPECT_THAT(meta["craned_version"], HasSubstr("craned"));
  EXPECT_EQ(meta["clock"], "sim");
  EXPECT_FALSE(meta["build_type"].empty());
  EXPECT_EQ(meta["config_sha256"], craned::safety::sha256_hex(config_text));
  EXPECT_EQ(meta["crane_config_sha256"], craned::safety::sha256_hex(crane_text));
  EXPECT_EQ(meta["model_sha256"], craned::safety::sha256_hex(model_text));
  EXPECT_EQ(meta["scanners"], "front,rear");
  EXPECT_FALSE(meta["start_time_utc"].empty()) << "the wall-clock start";
  std::map<std::string, std::string> attached;
  for (const auto& ai : r.attachment_indexes()) {
    const auto a = r.read_attachment(ai);
    attached[a.name] = std::string(a.data.begin(), a.data.end());
  }
  EXPECT_EQ(attached[rc::kConfigAttachment], config_text);
  EXPECT_EQ(attached[rc::kCraneAttachment], crane_text);
  EXPECT_EQ(attached[rc::kModelAttachment], model_text);
}

TEST(CranedRecord, APathThatCannotBeCreatedIsRefusedBeforeAnythingStarts) {
  std::string out;
  EXPECT_EQ(run("--config " + kConfig +
                    " --clock sim --duration 1 --no-dds --record /nonexistent-dir/run.mcap",
                &out),
            2)
      << out;
  EXPECT_THAT(out, HasSubstr("/nonexistent-dir/run.mcap"));
}

}  // namespace
