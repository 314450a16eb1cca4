// The controller sections of the configuration: read strictly, errors name
// the file, line, key and value; the factory's names and fingerprints.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "test_support.hpp"

namespace craned {
namespace {

using ::testing::HasSubstr;

std::string config_text() {
  std::ifstream in(test::config_file());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The project configuration with the first occurrence of `from` replaced.
std::string with(const std::string& from, const std::string& to) {
  std::string text = config_text();
  const std::size_t at = text.find(from);
  if (at == std::string::npos)
    throw std::logic_error("test setup: '" + from + "' not in crane.yaml");
  return text.replace(at, from.size(), to);
}

/// Reads the controller sections of `text`; returns the error message ("" if none).
std::string error_of(const std::string& text) {
  try {
    auto root = config::MapReader::from_string(text, "crane.yaml");
    auto section = root.map("crane");
    const CraneParams crane = read_crane_params(section);
    read_controllers_config(root, crane);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ControllersConfig, TheProjectConfigurationIsValid) {
  EXPECT_EQ(error_of(config_text()), "");
  const auto& c = *test::setup().controllers;
  EXPECT_DOUBLE_EQ(c.uniform_acceleration.accel_mps2, 0.2);
  EXPECT_GE(c.paper_braking_mpc.horizon_steps, c.paper_braking_mpc.control_moves);
}

TEST(ControllersConfig, DefaultsEqualTheProjectConfiguration) {
  const ControllersConfig defaults;
  for (const char* kind : {"optimal", "paper", "mpc", "ua"}) {
    EXPECT_EQ(fingerprint(kind, defaults), fingerprint(kind, *test::setup().controllers)) << kind;
  }
}

TEST(ControllersConfig, BadLambdaNamesKeyAndValue) {
  const std::string e = error_of(with("lambda_per_s: 0.6", "lambda_per_s: -1"));
  EXPECT_THAT(e, HasSubstr("paper_braking_mpc.lambda_per_s"));
  EXPECT_THAT(e, HasSubstr("-1"));
  EXPECT_THAT(e, HasSubstr("crane.yaml:"));
}

TEST(ControllersConfig, ControlMovesBeyondTheHorizonIsAnError) {
  const std::string e = error_of(with(
      "control_moves: 10          # Nc (moves after Nc are zero, eq. 10)", "control_moves: 50"));
  EXPECT_THAT(e, HasSubstr("paper_braking_mpc.control_moves"));
  EXPECT_THAT(e, HasSubstr("horizon_steps (40)"));
  EXPECT_THAT(e, HasSubstr("50"));
}

TEST(ControllersConfig, UnknownKeyIsAnError) {
  const std::string e = error_of(with("  accel_mps2: 0.2", "  accel_mps2: 0.2\n  jerk_mps3: 1.0"));
  EXPECT_THAT(e, HasSubstr("uniform_acceleration.jerk_mps3"));
  EXPECT_THAT(e, HasSubstr("unknown key"));
}

TEST(ControllersConfig, MissingKeyAndSectionAreErrors) {
  EXPECT_THAT(error_of(with("  c0: 0.97", "")),
              HasSubstr("positioning_mpc.c0: required key is missing"));
  EXPECT_THAT(error_of(with("uniform_acceleration:", "uniform_accel:")),
              HasSubstr("uniform_acceleration"));
}

TEST(ControllersConfig, BlockLengthsMustBeWholePeriods) {
  const std::string e = error_of(with("block_lengths: [1, 1,", "block_lengths: [1.5, 1,"));
  EXPECT_THAT(e, HasSubstr("braking_mpc.block_lengths"));
  EXPECT_THAT(e, HasSubstr("1.5"));
}

TEST(ControllersConfig, SwingMarginMustStayBelowTheLimit) {
  const std::string e = error_of(with("swing_margin_rad: 0.0003", "swing_margin_rad: 0.02"));
  EXPECT_THAT(e, HasSubstr("braking_mpc.swing_margin_rad"));
  EXPECT_THAT(e, HasSubstr("0.02"));
}

TEST(ControllersConfig, SoftenFactorMustBeBelowOne) {
  const std::string e = error_of(with("c0: 0.97", "c0: 1.0"));
  EXPECT_THAT(e, HasSubstr("positioning_mpc.c0"));
}

TEST(ControllersConfig, NotANumberIsAnError) {
  const std::string e = error_of(with("accel_mps2: 0.2", "accel_mps2: fast"));
  EXPECT_THAT(e, HasSubstr("uniform_acceleration.accel_mps2"));
  EXPECT_THAT(e, HasSubstr("fast"));
}

TEST(Factory, BuildsEveryControllerByName) {
  const auto& s = test::setup();
  for (const char* kind : {"optimal", "paper", "ua"}) {
    EXPECT_STREQ(make_braking_controller(kind, s.crane, *s.controllers)->name(), kind);
  }
  for (const char* kind : {"mpc", "ua"}) {
    EXPECT_STREQ(make_nominal_controller(kind, s.crane, *s.controllers)->name(), kind);
  }
}

TEST(Factory, UnknownNamesThrowNamingThem) {
  const auto& s = test::setup();
  try {
    // "fast" is a nominal controller, not a braking one.
    make_braking_controller("fast", s.crane, *s.controllers);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("'fast'"));
  }
  EXPECT_THROW(make_nominal_controller("optimal", s.crane, *s.controllers), std::invalid_argument);
  EXPECT_THROW(make_nominal_controller("quick", s.crane, *s.controllers), std::invalid_argument);
  EXPECT_THROW(fingerprint("quick", *s.controllers), std::invalid_argument);
}

TEST(Factory, FingerprintFollowsTheSettings) {
  ControllersConfig c = *test::setup().controllers;
  const std::string before = fingerprint("optimal", c);
  EXPECT_EQ(before, fingerprint("optimal", c));
  EXPECT_THAT(before, HasSubstr("controller=optimal"));
  EXPECT_EQ(fingerprint("paper", c), fingerprint("paper", c));
  c.braking_mpc.swing_margin_rad = 0.001;
  EXPECT_NE(before, fingerprint("optimal", c));
  EXPECT_NE(fingerprint("ua", c), fingerprint("mpc", c));
}

}  // namespace
}  // namespace craned
