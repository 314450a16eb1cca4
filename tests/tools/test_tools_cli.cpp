// Runs the built tools (build/bin/) and checks what other programs rely on:
// one JSON object with exactly the keys the issues name, and for bad
// arguments a message naming the flag or value with a non-zero exit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>

#include "craned/controllers/factory.hpp"
#include "craned/json/json.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/stop_monitor.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace {

struct ToolRun {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

ToolRun run(const std::string& args) {
  const std::string cmd = std::string("cd ") + CRANED_SOURCE_DIR + " && " + CRANED_BINARY_DIR +
                          "/bin/" + args + " 2>&1";
  ToolRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) r.out += buf.data();
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// The keys of the first JSON object's top level in `text` (no nesting).
std::set<std::string> top_level_keys(const std::string& text) {
  std::set<std::string> keys;
  int depth = 0;
  bool in_string = false;
  std::string current;
  bool after_key_candidate = false;
  for (std::size_t i = text.find('{'); i != std::string::npos && i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '"') {
        in_string = false;
        after_key_candidate = depth == 1;
      } else {
        current += c;
      }
      continue;
    }
    if (c == '"') {
      in_string = true;
      current.clear();
    } else if (c == ':' && after_key_candidate) {
      keys.insert(current);
      after_key_candidate = false;
    } else if (c == '{' || c == '[') {
      ++depth;
    } else if (c == '}' || c == ']') {
      if (--depth == 0) break;
    } else if (c != ' ') {
      after_key_candidate = false;
    }
  }
  return keys;
}

std::set<std::string> keys(std::initializer_list<const char*> list) {
  return {list.begin(), list.end()};
}

TEST(CraneBrakeCli, PrintsExactlyTheIssuesKeys) {
  const ToolRun r = run("crane-brake --config config/crane.yaml --v0 0.2");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(top_level_keys(r.out),
            keys({"controller", "v0", "theta0", "thetadot0", "trolley_distance_m",
                  "payload_reach_m", "stop_time_s", "max_swing_rad", "residual_swing_rad",
                  "max_force_n", "solve_us_p50", "solve_us_p99", "max_speed_mps"}))
      << r.out;
  EXPECT_THAT(r.out, ::testing::HasSubstr("\"controller\": \"optimal\""));
}

TEST(CraneBrakeCli, BadArgumentsNameTheFlagAndFail) {
  const ToolRun bad_number = run("crane-brake --config config/crane.yaml --v0 fast");
  EXPECT_NE(bad_number.exit_code, 0);
  EXPECT_THAT(bad_number.out, ::testing::HasSubstr("v0"));
  const ToolRun bad_kind =
      run("crane-brake --config config/crane.yaml --v0 0.2 --controller fancy");
  EXPECT_NE(bad_kind.exit_code, 0);
  EXPECT_THAT(bad_kind.out, ::testing::HasSubstr("fancy"));
  const ToolRun too_fast = run("crane-brake --config config/crane.yaml --v0 0.5");
  EXPECT_NE(too_fast.exit_code, 0);
  EXPECT_THAT(too_fast.out, ::testing::HasSubstr("0.5"));
  const ToolRun no_config = run("crane-brake --config /nonexistent.yaml --v0 0.2");
  EXPECT_NE(no_config.exit_code, 0);
  EXPECT_THAT(no_config.out, ::testing::HasSubstr("/nonexistent.yaml"));
}

TEST(CraneLimitCli, PrintsItsKeys) {
  const ToolRun r = run("crane-limit --config config/crane.yaml --v0 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(top_level_keys(r.out), keys({"v0", "theta0", "thetadot0", "limit_payload_reach_m"}))
      << r.out;
}

TEST(CraneLimitCli, MovePrintsExactlyTheIssuesKeys) {
  const ToolRun r = run("crane-limit --config config/crane.yaml --move 0.5");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(top_level_keys(r.out), keys({"distance_m", "min_time_s"})) << r.out;
  // 0.4991 m is the farthest 74 periods reach (docs/control.md): 75 periods.
  EXPECT_THAT(r.out, ::testing::HasSubstr("\"min_time_s\": 3.75"));
  const ToolRun bad = run("crane-limit --config config/crane.yaml --move far");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.out, ::testing::HasSubstr("move"));
  const ToolRun neither = run("crane-limit --config config/crane.yaml");
  EXPECT_NE(neither.exit_code, 0);
  EXPECT_THAT(neither.out, ::testing::HasSubstr("--v0"));
}

TEST(CraneMoveCli, PrintsExactlyTheIssuesKeys) {
  for (const char* c : {"fast", "mpc", "ua"}) {
    const ToolRun r =
        run(std::string("crane-move --config config/crane.yaml --distance 0.5 --controller ") + c);
    ASSERT_EQ(r.exit_code, 0) << r.out;
    EXPECT_EQ(top_level_keys(r.out),
              keys({"controller", "distance_m", "arrive_time_s", "max_swing_rad",
                    "residual_swing_rad", "max_speed_mps", "overshoot_m", "solve_us_p99"}))
        << r.out;
    EXPECT_THAT(r.out, ::testing::HasSubstr(std::string("\"controller\": \"") + c + "\""));
    EXPECT_THAT(r.out, ::testing::Not(::testing::HasSubstr("\"arrive_time_s\": null"))) << r.out;
  }
  const ToolRun moving =
      run("crane-move --config config/crane.yaml --distance -1 --v0 0.3 --theta0 0.015");
  ASSERT_EQ(moving.exit_code, 0) << moving.out;
}

TEST(CraneMoveCli, BadArgumentsNameTheValueAndFail) {
  const ToolRun kind = run("crane-move --config config/crane.yaml --distance 1 --controller quick");
  EXPECT_NE(kind.exit_code, 0);
  EXPECT_THAT(kind.out, ::testing::HasSubstr("quick"));
  const ToolRun distance = run("crane-move --config config/crane.yaml --distance nan");
  EXPECT_NE(distance.exit_code, 0);
  EXPECT_THAT(distance.out, ::testing::HasSubstr("distance"));
  const ToolRun missing = run("crane-move --config config/crane.yaml");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_THAT(missing.out, ::testing::HasSubstr("--distance"));
  const ToolRun fast = run("crane-move --config config/crane.yaml --distance 1 --v0 0.45");
  EXPECT_NE(fast.exit_code, 0);
  EXPECT_THAT(fast.out, ::testing::HasSubstr("0.45"));
  const ToolRun swing = run("crane-move --config config/crane.yaml --distance 1 --theta0 0.019");
  EXPECT_NE(swing.exit_code, 0);
  EXPECT_THAT(swing.out, ::testing::HasSubstr("0.019"));
  const ToolRun no_config = run("crane-move --config /nonexistent.yaml --distance 1");
  EXPECT_NE(no_config.exit_code, 0);
  EXPECT_THAT(no_config.out, ::testing::HasSubstr("/nonexistent.yaml"));
}

TEST(CraneBenchCli, ReferencePrintsExactlyTheIssuesKeys) {
  const ToolRun r = run("crane-bench --reference");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(top_level_keys(r.out),
            keys({"median_us", "p99_us", "max_us", "max_violation", "max_iterations"}))
      << r.out;
}

TEST(CraneScenarioCli, PaperScenarioSummaryHasExactlyTheIssuesKeys) {
  const ToolRun r = run("crane-scenario --scenario config/scenarios/paper-sim.yaml 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(top_level_keys(r.out), keys({"brake_time_s", "brake_velocity_mps", "zone_length_m",
                                         "stop_position_m", "min_clearance_m", "collision",
                                         "max_swing_rad", "max_swing_braking_rad", "stop_time_s"}))
      << r.out;
  EXPECT_THAT(r.out, ::testing::HasSubstr("\"collision\": false"));
  const ToolRun missing = run("crane-scenario --scenario /nonexistent.yaml");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_THAT(missing.out, ::testing::HasSubstr("/nonexistent.yaml"));
}

TEST(CraneLearnCli, JsonHasExactlyTheIssuesKeys) {
  const std::string out = std::string(CRANED_BINARY_DIR) + "/test_tools_cli_learned.yaml";
  // A small state grid keeps it short (the shipped grids take minutes).
  const ToolRun r =
      run("crane-learn --config config/crane.yaml --dv 0.05 --grid-v 3 --grid-theta 2 "
          "--grid-omega 2 --json --out " +
          out + " 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(top_level_keys(r.out),
            keys({"samples", "coefficients", "rms_m", "max_residual_m", "margin_m"}))
      << r.out;
  // Each sample: {"v", "trolley_distance_m", "payload_reach_m", "stop_time_s", "max_swing_rad"}.
  const std::size_t first = r.out.find("\"samples\"");
  ASSERT_NE(first, std::string::npos);
  const std::string sample = r.out.substr(r.out.find('{', first));
  EXPECT_EQ(top_level_keys(sample),
            keys({"v", "trolley_distance_m", "payload_reach_m", "stop_time_s", "max_swing_rad"}))
      << sample.substr(0, 200);
  const ToolRun bad = run("crane-learn --config config/crane.yaml --normal fancy --out " + out);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.out, ::testing::HasSubstr("fancy"));
}

// The evaluation's JSON keys (docs/safe-distance.md), and the seed chosen at
// run time is printed when none is given.
TEST(CraneLearnCli, EvaluateJsonHasTheDocumentedKeys) {
  const ToolRun r =
      run("crane-learn --config config/crane.yaml --evaluate 20 --model "
          "config/safe-distance.yaml --adversarial-starts 1 --adversarial-evaluations 8");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, ::testing::ContainsRegex("held-out states, seed [0-9]+"));
  const std::string json = r.out.substr(r.out.find("{\"states\""));
  EXPECT_EQ(top_level_keys(json),
            keys({"states", "seed", "amplitude_max_rad", "v_max_mps", "normal", "braking",
                  "envelope", "velocity", "state", "state_stop_time", "margin_use", "state_target",
                  "adversarial", "physics_check"}))
      << json;
  const ToolRun seeded =
      run("crane-learn --config config/crane.yaml --evaluate 5 --model "
          "config/safe-distance.yaml --seed 77 --adversarial-starts 0");
  EXPECT_THAT(seeded.out, ::testing::HasSubstr("\"seed\": 77"));
  const ToolRun bad =
      run("crane-learn --config config/crane.yaml --evaluate 5 --model "
          "config/safe-distance.yaml --normal ua");
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_THAT(bad.out, ::testing::HasSubstr("normal_controller"));
}

// Issue 9: state.reach_m scaled by 0.3 and given a fresh digest passed
// --check-config and the scenario then collided. Now both refuse it, naming
// the key; the unscaled copy of the same model passes (so the refusal is the
// scale's doing).
TEST(ToolsCli, AScaledLearnedModelIsRefusedByCheckConfigAndCraneScenario) {
  using namespace craned;
  const std::string src = CRANED_SOURCE_DIR;
  const std::string dir = std::string(CRANED_BINARY_DIR) + "/test_tools_cli_scaled";
  std::filesystem::create_directories(dir);
  const CraneParams crane = load_crane_params(src + "/config/crane.yaml");
  config::MapReader root = config::MapReader::from_file(src + "/config/crane.yaml");
  const auto controllers = read_controllers_config(root, crane);
  const safety::ModelFingerprints expected =
      safety::SafetyCycle::expected_fingerprints(crane, *controllers, "mpc", "optimal");
  const safety::LearnedModel model =
      safety::load_learned_model(src + "/config/safe-distance.yaml", &expected);
  ASSERT_TRUE(model.state.has_value());
  for (const double factor : {1.0, 0.3}) {
    safety::LearnedModel m = model;
    safety::StateGridData d = m.state->data();
    for (double& r : d.reach_m) r *= factor;
    for (double& r : d.sub_reach_m) r *= factor;
    m.state = safety::StatePredictor::from_parts(
        m.rope_length_m, m.gravity_mps2, m.state->envelope(), m.state->spec(), std::move(d));
    const std::string model_file = dir + "/model.yaml";
    safety::save_learned_model(m, model_file);  // a fresh digest
    YAML::Node daemon = YAML::LoadFile(src + "/config/craned.yaml");
    daemon["safe_distance"]["file"] = model_file;
    daemon["crane_config"] = src + "/config/crane.yaml";
    daemon["dds"]["config_file"] = src + "/config/cyclonedds.xml";
    std::ofstream(dir + "/craned.yaml") << daemon;
    YAML::Node scenario = YAML::LoadFile(src + "/config/scenarios/paper-sim.yaml");
    scenario["scenario"]["crane_config"] = src + "/config/crane.yaml";
    scenario["safe_distance"]["file"] = model_file;
    std::ofstream(dir + "/scenario.yaml") << scenario;

    const ToolRun check = run("craned --config " + dir + "/craned.yaml --check-config");
    const ToolRun sim = run("crane-scenario --scenario " + dir + "/scenario.yaml");
    if (factor == 1.0) {
      EXPECT_EQ(check.exit_code, 0) << check.out;
      EXPECT_EQ(sim.exit_code, 0) << sim.out;
    } else {
      EXPECT_EQ(check.exit_code, 2) << check.out;
      EXPECT_THAT(check.out, ::testing::HasSubstr("safe_distance_model.state.reach_m"));
      EXPECT_THAT(check.out, ::testing::HasSubstr("physically impossible"));
      EXPECT_NE(sim.exit_code, 0) << sim.out;
      EXPECT_THAT(sim.out, ::testing::HasSubstr("safe_distance_model.state.reach_m"));
    }
  }
}

}  // namespace

// crane-stops lists what the stop-performance monitor wrote: the stops with
// predicted and observed reach (text and --json), a plot, and a clear error
// for a broken history.
TEST(ToolsCli, CraneStopsListsPlotsAndRefusesABrokenHistory) {
  using namespace craned::safety;
  const std::string dir = std::string(CRANED_BINARY_DIR) + "/test_tools_cli_stops";
  std::filesystem::create_directories(dir);
  const std::string file = dir + "/stop-history.json";
  std::filesystem::remove(file);
  {
    StopMonitor m(file, "feed", 4);
    StopRecord a;
    a.v_mps = 0.2;
    a.predicted_reach_m = 0.25;
    a.observed_reach_m = 0.27;  // short by 2 cm
    a.region = 2;
    a.stop_time_s = 2.0;
    a.predicted_stop_time_s = 1.9;  // late by 0.1 s
    m.record(a);
    a.predicted_reach_m = 0.295;
    a.predicted_stop_time_s = 2.2;
    m.record(a);
    m.reset("tester");
  }
  const ToolRun text = run("crane-stops --history " + file);
  EXPECT_EQ(text.exit_code, 0) << text.out;
  EXPECT_THAT(text.out, ::testing::HasSubstr("2 stops, 1 resets"));
  EXPECT_THAT(text.out, ::testing::HasSubstr("SHORT"));
  EXPECT_THAT(text.out, ::testing::HasSubstr("by tester"));
  EXPECT_THAT(text.out, ::testing::HasSubstr("LATE"));
  const ToolRun j = run("crane-stops --history " + file + " --json");
  ASSERT_EQ(j.exit_code, 0) << j.out;
  const craned::json::Json parsed = craned::json::Json::parse(j.out);
  ASSERT_EQ(parsed["stops"].size(), 2u);
  EXPECT_EQ(parsed["stops"][0]["short"], true);
  EXPECT_NEAR(parsed["stops"][0]["shortfall_m"].get<double>(), 0.02, 1e-12);
  EXPECT_NEAR(parsed["stops"][0]["region_margin_m"].get<double>(), 0.025, 1e-12);
  EXPECT_EQ(parsed["stops"][1]["short"], false);
  EXPECT_EQ(parsed["stops"][0]["late"], true);
  EXPECT_NEAR(parsed["stops"][0]["stop_time_excess_s"].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(parsed["stops"][0]["region_stop_time_margin_s"].get<double>(), 0.15, 1e-12);
  EXPECT_EQ(parsed["stops"][1]["late"], false);
  EXPECT_NEAR(parsed["resets"][0]["region_stop_time_margin_s"][2].get<double>(), 0.15, 1e-12);
  EXPECT_EQ(parsed["resets"][0]["by"], "tester");
  const std::string png = dir + "/stops.png";
  std::filesystem::remove(png);
  const ToolRun p = run("crane-stops --history " + file + " --plot " + png);
  EXPECT_EQ(p.exit_code, 0) << p.out;
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  std::ofstream(file) << R"({"format": 1, "model_sha256": "feed", "region_margin_m": [0, 0],
                          "stops": [{"t_s": 0}], "resets": []})";
  const ToolRun broken = run("crane-stops --history " + file);
  EXPECT_EQ(broken.exit_code, 1) << broken.out;
  EXPECT_THAT(broken.out, ::testing::HasSubstr("stops[0].v_mps"));
}
