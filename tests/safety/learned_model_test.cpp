// The learned-model file: round trip, fingerprints refused, bad YAML named,
// the digest over every learned value.
#include "craned/safety/learned_model.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/model_fitting.hpp"
#include "test_models.hpp"

using namespace craned::safety;
using craned::CraneParams;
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
    CraneParams crane;
    crane.rope_length_m = 1.6;
    crane.gravity_mps2 = 9.8;
    m.state = test::synthetic_state(crane);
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
      {"theta_nodes: 3", "theta_nodes: 4", "safe_distance_model.state.reach_m"},
      {"format: 4", "format: 2", "safe_distance_model.format"},
      {"format: 4", "format: 3", "safe_distance_model.format"},
      {"  format: 4\n", "", "safe_distance_model.format"},
      {"content_sha256: ", "content_sha256: 00", "safe_distance_model.content_sha256"},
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

TEST(LearnedModel, AFormatThreeFileIsRefusedNamingTheFileTheFieldAndTheRemedy) {
  const std::string good = to_yaml(small_model(true));
  const std::string file = write("safety_format3.yaml", replace(good, "format: 4", "format: 3"));
  try {
    load_learned_model(file, nullptr);
    FAIL() << "a format-3 file was accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("safety_format3.yaml:"), std::string::npos) << what;
    EXPECT_NE(what.find("safe_distance_model.format"), std::string::npos) << what;
    EXPECT_NE(what.find("learn the model again"), std::string::npos) << what;
  }
}

// The arrays of format 4 are texts of numbers: each defect names the file,
// the field and the position, and nothing is read silently.
TEST(LearnedModel, BadArrayTextNamesTheFieldAndThePosition) {
  const std::string good = to_yaml(small_model(true));
  const std::string key = "    reach_m: |\n      ";
  const std::size_t at = good.find(key);
  ASSERT_NE(at, std::string::npos) << good.substr(0, 2000);
  const std::size_t first = at + key.size();
  // The first three numbers of state.reach_m: "a b c" -> the case's text.
  const std::size_t third_end =
      good.find_first_of(" \n", good.find(' ', good.find(' ', first) + 1) + 1);
  const std::string three = good.substr(first, third_end - first);
  const std::string two = three.substr(0, three.rfind(' '));
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {two + " abc", "value 3 (counting from 1) must be a number, got 'abc'"},
      {two + " nan", "value 3 (counting from 1) must be finite"},
      {two + " inf", "value 3 (counting from 1) must be finite"},
      {two + " -0.5", "value 3 (counting from 1) must be >= 0"},
      {two + " 0.5x", "value 3 (counting from 1) must be a number, got '0.5x'"},
      {two + " 1e999", "value 3 (counting from 1) must be a number"},
      {two + " 0x1p3", "value 3 (counting from 1) must be a number"},
      {two, "must have"},                 // one value too few
      {three + " 0.25", "one too many"},  // one too many
  };
  for (const Case& c : cases) {
    std::string text = good;
    text.replace(first, three.size(), c.text);
    const std::string file = write("safety_array.yaml", text);
    try {
      load_learned_model(file, nullptr);
      ADD_FAILURE() << "accepted: " << c.text;
    } catch (const ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("safety_array.yaml:"), std::string::npos) << what;
      EXPECT_NE(what.find("safe_distance_model.state.reach_m"), std::string::npos) << what;
      EXPECT_NE(what.find(c.expect), std::string::npos) << c.text << ": " << what;
    }
  }
  // The same values with other spacing are the same content (the digest agrees).
  std::string respaced = good;
  std::string wide = three;
  for (std::size_t i = wide.find(' '); i != std::string::npos; i = wide.find(' ', i + 3)) {
    wide.replace(i, 1, "  \t");
  }
  respaced.replace(first, three.size(), wide);
  EXPECT_NO_THROW(load_learned_model(write("safety_respaced.yaml", respaced), nullptr));
  // A format-3 sequence where format 4 has a text: refused, naming the format.
  std::string sequence = good;
  const std::size_t next = sequence.find("    stop_time_s: ", at);
  ASSERT_NE(next, std::string::npos);
  sequence.replace(at, next - at, "    reach_m: [" + two + "]\n");
  try {
    load_learned_model(write("safety_sequence.yaml", sequence), nullptr);
    ADD_FAILURE() << "a YAML sequence was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("format 3"), std::string::npos) << e.what();
  }
}

TEST(LearnedModel, NumberTextReadsBackEveryDoubleExactly) {
  using craned::config::Range;
  const std::vector<double> values = {
      0.0,    -0.0,     1.0 / 3.0, 0.1 + 0.2,  4.9406564584124654e-324,
      1e-310, 1.79e308, -2.5e-17,  12345678.9, 0.000500000005};
  std::string text;
  for (double v : values) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g ", v);
    text += buf;
  }
  const std::vector<double> back =
      parse_number_text(text, Range::any(), values.size(), values.size());
  ASSERT_EQ(back.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    EXPECT_EQ(std::memcmp(&back[i], &values[i], sizeof(double)), 0) << i;
  }
  // What the writer writes (shortest form) reads back bit-identical too.
  LearnedModel m = small_model(true);
  const std::string file = write("safety_exact.yaml", to_yaml(m));
  const LearnedModel loaded = load_learned_model(file, nullptr);
  EXPECT_EQ(loaded.state->data().reach_m, m.state->data().reach_m);
  EXPECT_EQ(loaded.state->data().sub_children, m.state->data().sub_children);
  EXPECT_EQ(content_digest(loaded), content_digest(m));
  EXPECT_TRUE(parse_number_text("", Range::any(), 0, 0).empty());
  EXPECT_THROW(parse_number_text("1 2", Range::any(), 0, 1), std::invalid_argument);
}
