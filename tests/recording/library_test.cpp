// The library of recordings (tests/data/recordings; docs/replay.md, "The
// library of recordings"):
//   RecordingLibrary.ReplaysWithTheSameDecisionsAndForces: the recording in
//     $CRANED_RECORDING (ctest recording_library_<NAME> of the sanitizer
//     build, at -O1) rerun by recording::replay, as crane-replay does;
//     $CRANED_FORCE_TOLERANCE_N (default 0: bit for bit; 0.01 in the
//     sanitizer build) as crane-replay --force-tolerance-n. It prints
//     whether the rerun was bit for bit.
//   RecordingLibrary.EveryRecordingIsSmallAndTheRequiredOnesAreThere: each
//     file < 2 MB; the paper's scenario, a walking person, a person stepping
//     in and a DDS STOP are in the library.
//   RecordingLibrary.TwoRecordingsTakeTheSameDecisions: $CRANED_RECORDING_A
//     and _B (the same entry recorded twice by record-library: ctest
//     recording_library_reproducible) hold the same messages on every topic,
//     the cycle records' wall-clock timing apart.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "craned/record/mcap.hpp"
#include "craned/recording/daemon_recorder.hpp"
#include "craned/recording/replay.hpp"

namespace {

namespace fs = std::filesystem;
using craned::recording::ReplayResult;

const fs::path kLibrary = fs::path(CRANED_SOURCE_DIR) / "tests/data/recordings";

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v == nullptr ? std::string() : std::string(v);
}

std::string modes(const std::vector<craned::recording::ModeChange>& v) {
  std::string s;
  for (const auto& m : v) s += m.mode + "@" + std::to_string(m.cycle) + " ";
  return s;
}

TEST(RecordingLibrary, ReplaysWithTheSameDecisionsAndForces) {
  const std::string file = env("CRANED_RECORDING");
  // Run by ctest only (recording_library_<NAME> sets it): without it the
  // run checked nothing, which must not pass as a check.
  ASSERT_FALSE(file.empty()) << "CRANED_RECORDING is not set (run ctest -R recording_library_)";
  const std::string tol = env("CRANED_FORCE_TOLERANCE_N");
  const double tolerance_n = tol.empty() ? 0.0 : std::stod(tol);
  const ReplayResult r = craned::recording::replay(file);
  const bool ok = craned::recording::within_tolerance(r, tolerance_n);
  std::printf("%s: %s (largest force difference %.3g N, %llu cycles differ)\n", file.c_str(),
              r.identical ? "bit for bit"
              : ok        ? "within the tolerance"
                          : "DIFFERENT",
              r.max_force_difference_n, static_cast<unsigned long long>(r.cycles_differing));
  std::string why;
  if (r.first_divergent_cycle) {
    why += "first divergent cycle " + std::to_string(*r.first_divergent_cycle) + ":";
    for (const auto& d : r.first_differences) {
      why += " " + d.field + " " + d.recorded + " -> " + d.replayed + ";";
    }
    why += "\n";
  }
  EXPECT_TRUE(ok) << file << " replays differently (re-record with record-library if intended):\n"
                  << why << "modes recorded " << modes(r.modes_recorded) << "\nmodes replayed "
                  << modes(r.modes_replayed) << "\n"
                  << craned::recording::replay_json(r, tolerance_n);
  EXPECT_EQ(r.cycles_replayed, r.cycles_recorded);
  EXPECT_EQ(r.modes_recorded.size(), r.modes_replayed.size());
  EXPECT_EQ(r.brake_decision_t_s_recorded, r.brake_decision_t_s_replayed);
  EXPECT_LE(r.max_force_difference_n, tolerance_n);
}

TEST(RecordingLibrary, EveryRecordingIsSmallAndTheRequiredOnesAreThere) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(kLibrary)) {
    if (e.path().extension() != ".mcap") continue;
    names.insert(e.path().stem().string());
    EXPECT_LT(e.file_size(), 2'000'000u) << e.path() << ": the library's files stay under 2 MB";
  }
  for (const char* required : {"paper", "walking-person", "person-stepping-in", "dds-stop"}) {
    EXPECT_EQ(names.count(required), 1u) << required << ".mcap is missing from " << kLibrary;
  }
}

/// Every message of the file by topic, as text; the cycle records without
/// the fields a rerun does not reproduce (wall-clock timing).
std::map<std::string, std::vector<std::string>> messages(const std::string& file) {
  std::map<std::string, std::vector<std::string>> out;
  const auto r = craned::record::mcap::McapReader::open(file);
  r.for_each_message([&](const craned::record::mcap::MessageView& m) {
    std::string text(reinterpret_cast<const char*>(m.data.data()), m.data.size());
    if (m.channel->topic == craned::recording::kCycleTopic) {
      nlohmann::json j = nlohmann::json::parse(text);
      for (const char* k : {"latency_us", "exec_us", "solve_us", "command_us"}) j.erase(k);
      text = j.dump();
    }
    out[m.channel->topic].push_back(std::to_string(m.log_time) + " " + text);
  });
  return out;
}

TEST(RecordingLibrary, TwoRecordingsTakeTheSameDecisions) {
  const std::string a = env("CRANED_RECORDING_A"), b = env("CRANED_RECORDING_B");
  ASSERT_FALSE(a.empty() || b.empty())
      << "CRANED_RECORDING_A / _B are not set (run ctest -R recording_library_reproducible)";
  const auto ma = messages(a), mb = messages(b);
  ASSERT_EQ(ma.size(), mb.size());
  for (const auto& [topic, list] : ma) {
    ASSERT_EQ(mb.count(topic), 1u) << topic;
    const auto& other = mb.at(topic);
    ASSERT_EQ(list.size(), other.size()) << topic;
    for (std::size_t i = 0; i < list.size(); ++i) {
      ASSERT_EQ(list[i], other[i]) << topic << " message " << i;
    }
  }
  EXPECT_GT(ma.at(craned::recording::kCycleTopic).size(), 10u);
}

}  // namespace
