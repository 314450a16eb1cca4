// The strict reader of the safe_distance: and supervisor: sections.
#include "craned/safety/safety_config.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace craned::safety;
using craned::config::ConfigError;
using craned::config::MapReader;

namespace {

const char* kGood = R"(safe_distance:
  model: state
  file: safe-distance.yaml
  payload_width_m: 0.1
  payload_height_m: 0.1
  expansion_k: 0.8
  sensor_latency_s: 0.05
  tracker:
    gate_m: 0.4
    range_noise_m: 0.003
supervisor:
  auto_resume: true
  clear_hysteresis_m: 0.3
  clear_time_s: 1.5
)";

std::string error_of(const std::string& text) {
  MapReader root = MapReader::from_string(text, "craned.yaml");
  try {
    read_safety_settings(root, "/etc/craned");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}

}  // namespace

TEST(SafetyConfig, ReadsEveryKeyAndResolvesTheModelFile) {
  MapReader root = MapReader::from_string(kGood, "craned.yaml");
  const SafetySettings s = read_safety_settings(root, "/etc/craned");
  EXPECT_EQ(s.safe_distance.model, PredictorKind::kState);
  EXPECT_EQ(s.safe_distance.file, "/etc/craned/safe-distance.yaml");
  EXPECT_DOUBLE_EQ(s.safe_distance.expansion_k, 0.8);
  EXPECT_DOUBLE_EQ(s.safe_distance.sensor_latency_s, 0.05);
  EXPECT_DOUBLE_EQ(s.safe_distance.tracker.gate_m, 0.4);
  EXPECT_DOUBLE_EQ(s.safe_distance.tracker.alpha, TrackerSettings{}.alpha);  // default
  EXPECT_DOUBLE_EQ(s.safe_distance.tracker.range_noise_m, 0.003);
  EXPECT_DOUBLE_EQ(s.safe_distance.tracker.velocity_significance,
                   TrackerSettings{}.velocity_significance);
  EXPECT_TRUE(s.supervisor.auto_resume);
  EXPECT_DOUBLE_EQ(s.supervisor.clear_hysteresis_m, 0.3);
  EXPECT_DOUBLE_EQ(s.supervisor.clear_time_s, 1.5);
  EXPECT_DOUBLE_EQ(s.rest.velocity_mps, RestCriterion{}.velocity_mps);
}

TEST(SafetyConfig, ErrorsNameTheKeyAndValue) {
  const std::string good = kGood;
  struct Case {
    std::string from, to, expect;
  };
  const Case cases[] = {
      {"model: state", "model: guess",
       "craned.yaml:2: safe_distance.model: must be one of velocity, state, got 'guess'"},
      {"expansion_k: 0.8", "expansion_k: -0.8",
       "safe_distance.expansion_k: must be in [0, 10], got -0.8"},
      {"  sensor_latency_s: 0.05\n", "", "safe_distance.sensor_latency_s: required key is missing"},
      {"gate_m: 0.4", "gate_m: 0", "safe_distance.tracker.gate_m: must be > 0, got 0"},
      {"gate_m: 0.4", "gate: 0.4", "safe_distance.tracker.gate: unknown key"},
      {"range_noise_m: 0.003", "range_noise_m: -0.003",
       "safe_distance.tracker.range_noise_m: must be in [0, 1], got -0.003"},
      {"auto_resume: true", "auto_resume: yes", "supervisor.auto_resume: must be true or false"},
      {"clear_time_s: 1.5", "clear_time_s: -1", "supervisor.clear_time_s: must be >= 0, got -1"},
      {"sensor_latency_s: 0.05", "sensor_latency_s: 0.5",
       "safe_distance.tracker.coast_time_s: must exceed"},
  };
  for (const Case& c : cases) {
    const std::string what = error_of(replace(good, c.from, c.to));
    EXPECT_NE(what.find(c.expect), std::string::npos) << "got: " << what;
  }
}
