// RESET_STOP_MARGINS end to end (issue 13): craned as its own process with
// DDS Security and a stop history whose region margins are widened, an
// operator's reset over DDS, and the monitor-only identity's refused.
//   1. The demo (craned.yaml's GOTO into the obstacle, simulated clock, no
//      DDS) brakes once: its stop history holds this model's digest.
//   2. Every region of that history is widened by a (synthetic) short stop
//      through safety::StopMonitor, as a weak plant would have done.
//   3. craned (real clock, DDS Security, at rest) applies them at start-up:
//      the braking reach it publishes at rest carries the widening.
//   4. The monitor identity's reset-stop-margins is refused by DDS Security
//      (its permissions grant no command writer): nothing changes.
//   5. The operator's reset: COMMAND_APPLIED for alice, the reset in the
//      history (by alice, the margins it removed), every margin 0 on disk,
//      the published reach back to the learned model's, the journal names
//      alice; a restart applies no margin.
// The secured command path's other refusals (no certificate, another CA,
// another crane, a forged permissions document, malformed commands) are
// tested for every kind in security_test.cpp and command_validator_test.cpp.
// DDS domain 175.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "craned/safety/offline/stop_monitor.hpp"
#include "dds_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

const std::string kBin = CRANED_BINARY_DIR "/bin/";
const std::string kSrc = CRANED_SOURCE_DIR;
constexpr int kDomain = 175;

using craned::dds::testing::Result;

Result run(const std::string& command) {
  return craned::dds::testing::run(command + " 2>&1");
}

using craned::dds::testing::eventually;
using craned::dds::testing::make_test_pki;
using craned::dds::testing::read_file;
using craned::dds::testing::security_yaml;

void replace_once(std::string& text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

// A number field of crane-monitor's JSON line (NaN when absent).
double json_number(const std::string& line, const std::string& key) {
  const std::regex re("\"" + key + "\":(-?[0-9.eE+-]+)");
  std::smatch m;
  if (!std::regex_search(line, m, re)) return std::nan("");
  return std::stod(m[1].str());
}

TEST(StopMarginsOverDds, AnOperatorsResetClearsTheHistoryAndTheMarginsInEffectAMonitorsIsRefused) {
  char tmpl[] = "/tmp/craned-stopdds-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string pki = dir + "/pki";
  const std::string id = make_test_pki(kSrc + "/tools/craned-pki", pki);
  ASSERT_FALSE(id.empty()) << "craned-pki failed";
  for (const char* f : {"crane.yaml", "safe-distance.yaml", "cyclonedds.xml"}) {
    fs::copy_file(kSrc + "/config/" + f, dir + "/" + f);
  }
  fs::create_directories(dir + "/state");
  std::string yaml = read_file(kSrc + "/config/craned.yaml");
  replace_once(yaml, "domain_id: 0", "domain_id: " + std::to_string(kDomain));
  yaml += "\nstop_monitor:\n  state_directory: state\n";
  // The demo: its GOTO brakes in front of the obstacle (no DDS).
  std::ofstream(dir + "/demo.yaml") << yaml;
  // The crane under test: armed, no GOTO (at rest), DDS Security.
  replace_once(yaml, "  goto_m: 1.8\n", "");
  replace_once(yaml, "  crane_id: crane-1\n", "  crane_id: crane-1\n" + security_yaml(id));
  std::ofstream(dir + "/craned.yaml") << yaml;
  const std::string history = dir + "/state/stop-history.json";

  // 1. The demo's braking writes the history with the model's digest.
  const Result demo =
      run(kBin + "craned --config " + dir + "/demo.yaml --clock sim --duration 8 --no-dds");
  ASSERT_EQ(demo.exit_code, 0) << demo.out;
  ASSERT_TRUE(fs::exists(history)) << demo.out;
  const craned::safety::StopHistory h0 = craned::safety::read_stop_history(history);
  ASSERT_GE(h0.stops.size(), 1u);
  const int regions = static_cast<int>(h0.region_margin_m.size());
  ASSERT_GT(regions, 0);

  // 2. Every region widened by 0.3 m (+ the monitor's 5 mm), as short stops would.
  constexpr double kShortfallM = 0.3;
  {
    craned::safety::StopMonitor m(history, h0.model_sha256, regions);
    for (int r = 0; r < regions; ++r) {
      craned::safety::StopRecord s;
      s.decision_t_s = 10.0 + r;
      s.v_mps = 0.2;
      s.predicted_reach_m = 0.1;
      s.observed_reach_m = 0.1 + kShortfallM;
      s.stop_time_s = 2.0;
      s.region = r;
      ASSERT_TRUE(m.record(s).short_stop);
    }
  }
  const craned::safety::StopHistory widened = craned::safety::read_stop_history(history);
  for (double m : widened.region_margin_m) ASSERT_GT(m, kShortfallM);

  // 3. craned applies them at start-up; its reach at rest carries them.
  const std::string log = dir + "/craned.log";
  const std::string pidfile = dir + "/craned.pid";
  ASSERT_EQ(std::system(("sh -c 'echo $$ > " + pidfile + "; exec " + kBin + "craned --config " +
                         dir + "/craned.yaml --clock real --duration 90' >" + log + " 2>&1 &")
                            .c_str()),
            0);
  int pid = -1;
  ASSERT_TRUE(eventually(
      [&] {
        std::ifstream in(pidfile);
        return static_cast<bool>(in >> pid);
      },
      10s));
  ASSERT_TRUE(eventually(
      [&] { return read_file(log).find("control loop running") != std::string::npos; }, 30s))
      << read_file(log);
  EXPECT_THAT(read_file(log),
              HasSubstr(std::to_string(regions) + " region margin(s) widened applied"));
  const std::string dds = " --domain " + std::to_string(kDomain) +
                          " --crane-id crane-1 --dds-config " + dir + "/cyclonedds.xml";
  // The braking reach x_d at rest, from the published state.
  const auto reach_at_rest = [&]() {
    const Result s = run(kBin + "crane-monitor" + dds + " --once --json --timeout 20 --security " +
                         pki + "/watcher");
    EXPECT_EQ(s.exit_code, 0) << s.out;
    return std::abs(json_number(s.out, "predicted_reach_m") - json_number(s.out, "x_m"));
  };
  const double before = reach_at_rest();
  EXPECT_GT(before, kShortfallM) << "the widened margin is in effect";

  // 4. The monitor identity cannot command: refused by DDS Security.
  const Result refused = run(kBin + "crane-cmd" + dds + " --timeout 3 --security " + pki +
                             "/watcher " + "reset-stop-margins");
  EXPECT_EQ(refused.exit_code, 4) << refused.out;
  EXPECT_THAT(refused.out, HasSubstr("Not Allowed By Security"));
  {
    const craned::safety::StopHistory h = craned::safety::read_stop_history(history);
    EXPECT_TRUE(h.resets.empty());
    for (double m : h.region_margin_m) EXPECT_GT(m, kShortfallM);
  }

  // 5. The operator's reset.
  const Result reset = run(kBin + "crane-cmd" + dds + " --timeout 20 --security " + pki +
                           "/alice reset-stop-margins");
  EXPECT_EQ(reset.exit_code, 0) << reset.out << read_file(log);
  EXPECT_THAT(reset.out, HasSubstr("\"kind\":\"COMMAND_APPLIED\""));
  EXPECT_THAT(reset.out, HasSubstr("\"command_sender\":\"alice\""));
  // Logged in the history (the monitor's thread writes it within 50 ms).
  ASSERT_TRUE(
      eventually([&] { return !craned::safety::read_stop_history(history).resets.empty(); }, 10s));
  const craned::safety::StopHistory after = craned::safety::read_stop_history(history);
  ASSERT_EQ(after.resets.size(), 1u);
  EXPECT_EQ(after.resets[0].by, "alice");
  EXPECT_FALSE(after.resets[0].wall_time.empty());
  EXPECT_EQ(after.resets[0].region_margin_m, widened.region_margin_m) << "what it removed";
  for (double m : after.region_margin_m) EXPECT_EQ(m, 0.0);
  EXPECT_EQ(after.stops.size(), widened.stops.size()) << "the stops are kept";
  // The margins in effect: the reach at rest is the learned model's again.
  // At rest the learned reach itself moves by a few cm with the sensed
  // residual swing (the cells around v = 0 carry the largest margins), far
  // less than the 0.3 m widening: dropping by half of it shows it is gone.
  const double now = reach_at_rest();
  EXPECT_LT(now, before - 0.5 * kShortfallM) << "before " << before;
  EXPECT_THAT(read_file(log), HasSubstr("region margins reset to the learned model by alice"));

  kill(pid, SIGTERM);
  ASSERT_TRUE(
      eventually([&] { return read_file(log).find("stopped after") != std::string::npos; }, 30s))
      << read_file(log);
  EXPECT_THAT(read_file(log), HasSubstr("region margins applied, 1 resets"));

  // A restart applies no margin (the file's are the learned model's).
  const Result again =
      run(kBin + "craned --config " + dir + "/craned.yaml --clock sim --duration 1 --no-dds");
  EXPECT_EQ(again.exit_code, 0) << again.out;
  EXPECT_THAT(again.out, HasSubstr(" 0 region margin(s) widened applied"));
  fs::remove_all(dir);
}

}  // namespace
