// The stop history on disk (issue 13): written durably (a temporary file in
// the same directory, fsync'ed, renamed over the history, the directory
// fsync'ed), so that a crash leaves the old or the new file whole; a
// temporary file left by an interrupted write is removed at start-up and
// never read; a torn history is a start-up error naming the file; a write
// that fails leaves the file as it was, names the file and the cause, and
// the monitor's judgement and margins in memory stand (the next write that
// succeeds writes it all).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "craned/safety/offline/stop_monitor.hpp"

namespace craned::safety {
namespace {

namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) {
  const std::string dir = std::string(CRANED_BINARY_DIR) + "/stop_history_file_test/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read_text(const std::string& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

StopRecord short_stop(int region, double shortfall_m) {
  StopRecord r;
  r.decision_t_s = 1.0;
  r.v_mps = 0.2;
  r.predicted_reach_m = 0.1;
  r.observed_reach_m = 0.1 + shortfall_m;
  r.stop_time_s = 2.0;
  r.region = region;
  return r;
}

TEST(StopHistoryFile, IsReplacedThroughARenameAndLeavesNoTemporaryFile) {
  const std::string file = fresh_dir("rename") + "/stop-history.json";
  write_durably(file, "old\n");
  EXPECT_EQ(read_text(file), "old\n");
  write_durably(file, "new\n");
  EXPECT_EQ(read_text(file), "new\n");
  EXPECT_FALSE(fs::exists(stop_history_temp_file(file)));
  {
    StopMonitor m(fs::path(file).parent_path().string() + "/h.json", "abc", 4);
    m.record(short_stop(1, 0.02));
  }
  const StopHistory h = read_stop_history(fs::path(file).parent_path().string() + "/h.json");
  EXPECT_DOUBLE_EQ(h.region_margin_m[1], 0.025);
  EXPECT_FALSE(fs::exists(fs::path(file).parent_path().string() + "/h.json.tmp"));
}

// A crash between the temporary file's write and the rename leaves it
// behind, possibly torn: the history is the file before it.
TEST(StopHistoryFile, ATemporaryFileLeftByACrashIsRemovedAndNeverRead) {
  const std::string file = fresh_dir("leftover") + "/stop-history.json";
  {
    StopMonitor m(file, "abc", 4);
    m.record(short_stop(2, 0.01));
  }
  std::ofstream(stop_history_temp_file(file)) << R"({"format": 1, "model_sha256": "abc", "regi)";
  StopMonitor again(file, "abc", 4);
  EXPECT_TRUE(again.leftover_removed());
  EXPECT_FALSE(fs::exists(stop_history_temp_file(file)));
  EXPECT_DOUBLE_EQ(again.region_margins_m()[2], 0.015);
  EXPECT_EQ(again.history().size(), 1u);
  // Only the temporary file: no history yet, nothing read.
  const std::string only = fresh_dir("leftover-only") + "/stop-history.json";
  std::ofstream(stop_history_temp_file(only)) << "{";
  StopMonitor fresh(only, "abc", 4);
  EXPECT_TRUE(fresh.leftover_removed());
  EXPECT_TRUE(fresh.history().empty());
  StopMonitor clean(file, "abc", 4);
  EXPECT_FALSE(clean.leftover_removed());
}

// Our writes cannot tear the history; a disk can: a truncated file is a
// start-up error naming the file, never silently replaced (its margins may
// be what keeps the predictor long enough).
TEST(StopHistoryFile, ATornHistoryIsAStartUpErrorNamingTheFile) {
  const std::string file = fresh_dir("torn") + "/stop-history.json";
  {
    StopMonitor m(file, "abc", 4);
    m.record(short_stop(0, 0.01));
  }
  const std::string whole = read_text(file);
  std::ofstream(file, std::ios::trunc) << whole.substr(0, whole.size() / 2);
  try {
    StopMonitor torn(file, "abc", 4);
    FAIL() << "a torn history was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(file + ": not JSON"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_text(file), whole.substr(0, whole.size() / 2)) << "left for the operator";
}

// The temporary file cannot be created (here: a directory in its place,
// which stops root too; a read-only or full disk fails the same call), then
// the rename cannot replace the history (a directory in its place).
TEST(StopHistoryFile, AWriteThatFailsLeavesTheFileNamesTheCauseAndKeepsTheMarginsInMemory) {
  const std::string dir = fresh_dir("fails");
  const std::string file = dir + "/stop-history.json";
  StopMonitor m(file, "abc", 4);
  m.record(short_stop(1, 0.01));
  const std::string before = read_text(file);
  fs::create_directories(stop_history_temp_file(file) + "/blocked");
  try {
    m.record(short_stop(3, 0.02));
    FAIL() << "the write did not fail";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(stop_history_temp_file(file) + ": cannot be created"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(read_text(file), before) << "the history as it was";
  EXPECT_DOUBLE_EQ(m.region_margins_m()[3], 0.025) << "judged and widened in memory";
  EXPECT_EQ(m.history().size(), 2u);
  try {
    m.reset("alice");
    FAIL() << "the write did not fail";
  } catch (const std::runtime_error&) {
  }
  EXPECT_DOUBLE_EQ(m.region_margins_m()[3], 0.0) << "the reset is in effect in memory";
  // The disk writable again: the next write brings the file up to date.
  fs::remove_all(stop_history_temp_file(file));
  m.record(short_stop(0, 0.03));
  StopHistory h = read_stop_history(file);
  EXPECT_EQ(h.stops.size(), 3u);
  ASSERT_EQ(h.resets.size(), 1u);
  EXPECT_DOUBLE_EQ(h.resets[0].region_margin_m[3], 0.025);
  EXPECT_DOUBLE_EQ(h.region_margin_m[0], 0.035);

  // The rename fails: the temporary file is removed, the history unchanged.
  const std::string other = dir + "/other.json";
  fs::create_directories(other + "/blocked");
  try {
    write_durably(other, "x\n");
    FAIL() << "the rename did not fail";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(other + ": cannot be replaced (rename)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(stop_history_temp_file(other)));
  EXPECT_TRUE(fs::is_directory(other + "/blocked"));
}

// A history of format 1 (before the stop time was judged) is read: its
// reach margins apply, its stop-time margins are 0, its stops are marked
// not judged on time; written back as format 2 with those fields null.
TEST(StopHistoryFile, AFormatOneHistoryIsReadItsStopsNotJudgedOnTime) {
  const std::string file = fresh_dir("format1") + "/stop-history.json";
  std::ofstream(file) << R"({"format": 1, "model_sha256": "abc", "region_margin_m": [0, 0.02],
    "stops": [{"t_s": 1, "v_mps": 0.2, "theta_rad": 0, "theta_dot_radps": 0, "region": 1,
               "predicted_reach_m": 0.1, "observed_reach_m": 0.115, "stop_time_s": 2,
               "short": true, "shortfall_m": 0.015, "region_margin_m": 0.02}],
    "resets": [{"wall_time": "2026-01-01T00:00:00Z", "by": "op", "region_margin_m": [0, 0]}]})";
  StopMonitor m(file, "abc", 2);
  EXPECT_DOUBLE_EQ(m.region_margins_m()[1], 0.02);
  EXPECT_EQ(m.region_stop_time_margins_s()[1], 0.0);
  ASSERT_EQ(m.history().size(), 1u);
  EXPECT_FALSE(m.history()[0].verdict.stop_time_judged);
  StopRecord late = short_stop(1, -0.05);
  late.predicted_stop_time_s = 1.5;  // observed 2.0 s: late by 0.5 s
  const StopVerdict v = m.record(late);
  EXPECT_TRUE(v.late_stop);
  EXPECT_FALSE(v.short_stop);
  EXPECT_DOUBLE_EQ(v.region_stop_time_margin_s, 0.55);
  const std::string text = read_text(file);
  EXPECT_NE(text.find("\"format\": 2"), std::string::npos) << text;
  EXPECT_NE(text.find("\"predicted_stop_time_s\": null"), std::string::npos) << text;
  const StopHistory h = read_stop_history(file);
  EXPECT_FALSE(h.stops[0].verdict.stop_time_judged);
  EXPECT_TRUE(h.stops[1].verdict.stop_time_judged);
  EXPECT_TRUE(h.stops[1].verdict.late_stop);
  EXPECT_DOUBLE_EQ(h.region_stop_time_margin_s[1], 0.55);
  ASSERT_EQ(h.resets.size(), 1u);
  EXPECT_EQ(h.resets[0].region_stop_time_margin_s, std::vector<double>(2, 0.0));
}

}  // namespace
}  // namespace craned::safety
