// The learned-model file: round trip, fingerprints refused, bad YAML named.
#include "craned/safety/learned_model.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/model_fitting.hpp"

using namespace craned::safety;
using craned::config::ConfigError;

namespace {

LearnedModel small_model(bool with_state) {
  std::vector<VelocitySample> samples;
  for (int i = 0; i < 12; ++i) {
    VelocitySample s;
    s.v_mps = 0.3 * i / 11;
    s.payload_reach_m = 1.0 * s.v_mps + 2.0 * s.v_mps * s.v_mps + (i % 2 ? 0.002 : 0.0);
    s.trolley_distance_m = 0.9 * s.payload_reach_m;
    s.stop_time_s = 10 * s.v_mps;
    s.max_swing_rad = 0.01;
    samples.push_back(s);
  }
  LearnedModel m;
  m.fingerprints = {"M=20 crane-a", "mpc", "controller=mpc a", "optimal", "controller=optimal b"};
  m.rope_length_m = 1.6;
  m.gravity_mps2 = 9.8;
  m.v_max_mps = 0.3;
  m.dv_mps = 0.3 / 11;
  m.velocity = fit_safe_distance_model(samples, PolynomialSpec{});
  if (with_state) {
    StateGridSpec g;
    g.v_nodes = 3;
    g.amplitude_nodes = 2;
    g.phase_nodes = 4;
    g.amplitude_max_rad = 0.015;
    const std::size_t n = 3 * 2 * 4;
    std::vector<double> reach(n), stop(n);
    for (std::size_t i = 0; i < n; ++i) {
      reach[i] = 0.01 * static_cast<double>(i);
      stop[i] = 1.0 + 0.1 * static_cast<double>(i);
    }
    m.state = StatePredictor::from_parts(0.3, 1.6, 9.8, g, reach, stop, 0.004, 0.2, 0.002);
  }
  return m;
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = std::string(CRANED_BINARY_DIR) + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

}  // namespace

TEST(LearnedModel, RoundTripKeepsEverything) {
  const LearnedModel m = small_model(true);
  const std::string file = write("safety_roundtrip.yaml", to_yaml(m));
  const LearnedModel back = load_learned_model(file, &m.fingerprints);
  ASSERT_EQ(back.velocity.coefficients().size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(back.velocity.coefficients()[static_cast<std::size_t>(i)],
                m.velocity.coefficients()[static_cast<std::size_t>(i)], 1e-9);
  }
  EXPECT_EQ(back.velocity.samples().size(), 12u);
  EXPECT_NEAR(back.velocity.margin_m(), m.velocity.margin_m(), 1e-12);
  ASSERT_TRUE(back.state.has_value());
  EXPECT_NEAR(back.state->predict(0.1, 0.005, 0.01).reach_m,
              m.state->predict(0.1, 0.005, 0.01).reach_m, 1e-9);
  for (double v : {0.0, 0.1, 0.25})
    EXPECT_NEAR(back.velocity.predict(v), m.velocity.predict(v), 1e-9);
}

TEST(LearnedModel, ModelOfAnotherCraneIsRefusedNamingBothFingerprints) {
  const LearnedModel m = small_model(false);
  const std::string file = write("safety_other_crane.yaml", to_yaml(m));
  ModelFingerprints expected = m.fingerprints;
  expected.crane = "M=25 crane-b";
  try {
    load_learned_model(file, &expected);
    FAIL() << "a model learned for another crane was accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("crane_fingerprint"), std::string::npos) << what;
    EXPECT_NE(what.find("M=20 crane-a"), std::string::npos) << what;
    EXPECT_NE(what.find("M=25 crane-b"), std::string::npos) << what;
    EXPECT_NE(what.find(file), std::string::npos) << what;
  }
}

TEST(LearnedModel, ModelOfOtherControllersIsRefused) {
  const LearnedModel m = small_model(false);
  const std::string file = write("safety_other_ctrl.yaml", to_yaml(m));
  ModelFingerprints expected = m.fingerprints;
  expected.braking = "controller=optimal c";
  EXPECT_THROW(load_learned_model(file, &expected), ConfigError);
  expected = m.fingerprints;
  expected.normal_kind = "ua";
  try {
    load_learned_model(file, &expected);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("normal_controller"), std::string::npos) << e.what();
  }
}

TEST(LearnedModel, BadYamlNamesTheKey) {
  const LearnedModel m = small_model(true);
  const std::string good = to_yaml(m);
  struct Case {
    std::string from, to, key;
  };
  const Case cases[] = {
      {"degree: 3", "degree: 9", "safe_distance_model.velocity.degree"},
      {"through_origin: true", "through_origin: maybe",
       "safe_distance_model.velocity.through_origin"},
      {"margin_m: ", "margin_m: -1 #", "safe_distance_model.velocity.margin_m"},
      {"  dv_mps: ", "  surprise: 1\n  dv_mps: ", "safe_distance_model.surprise"},
      {"phase_nodes: 4", "phase_nodes: 5", "safe_distance_model.state.reach_m"},
  };
  for (const Case& c : cases) {
    const std::string file = write("safety_bad.yaml", replace(good, c.from, c.to));
    try {
      load_learned_model(file, nullptr);
      ADD_FAILURE() << "accepted: " << c.to;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(c.key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("safety_bad.yaml:"), std::string::npos) << e.what();
    }
  }
}

TEST(LearnedModel, AMarginEditedBelowTheSamplesIsRefused) {
  LearnedModel m = small_model(false);
  ASSERT_GT(m.velocity.margin_m(), 0.0);
  std::string text = to_yaml(m);
  const std::string key = "    margin_m: ";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const std::size_t end = text.find('\n', at);
  text.replace(at, end - at, key + "0");
  const std::string file = write("safety_margin.yaml", text);
  EXPECT_THROW(load_learned_model(file, nullptr), ConfigError);
}
