// The crane parameters file: the paper's crane, and strict validation.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "craned/model/crane_params.hpp"

using craned::CraneParams;
using craned::config::ConfigError;
using craned::config::MapReader;
using ::testing::HasSubstr;

namespace {

const char* kValid =
    "crane:\n"
    "  trolley_mass_kg: 20.0\n"
    "  payload_mass_kg: 5.0\n"
    "  rope_length_m: 1.6\n"
    "  gravity_mps2: 9.8\n"
    "  period_s: 0.05\n"
    "  theta_max_rad: 0.02\n"
    "  force_max_n: 10.0\n"
    "  v_max_mps: 0.3\n";

CraneParams parse(const std::string& text) {
  auto root = MapReader::from_string(text, "crane.yaml");
  auto section = root.map("crane");
  return craned::read_crane_params(section);
}

std::string with(const std::string& key, const std::string& value) {
  std::string text = kValid;
  const auto pos = text.find("  " + key + ":");
  const auto end = text.find('\n', pos);
  return text.replace(pos, end - pos, "  " + key + ": " + value);
}

TEST(CraneParams, ShippedConfigIsThePapersCrane) {
  const CraneParams p = craned::load_crane_params(CRANED_SOURCE_DIR "/config/crane.yaml");
  EXPECT_DOUBLE_EQ(p.trolley_mass_kg, 20.0);
  EXPECT_DOUBLE_EQ(p.payload_mass_kg, 5.0);
  EXPECT_DOUBLE_EQ(p.rope_length_m, 1.6);
  EXPECT_DOUBLE_EQ(p.gravity_mps2, 9.8);
  EXPECT_DOUBLE_EQ(p.period_s, 0.05);
  EXPECT_DOUBLE_EQ(p.theta_max_rad, 0.02);
  EXPECT_DOUBLE_EQ(p.force_max_n, 10.0);
  EXPECT_DOUBLE_EQ(p.v_max_mps, 0.3);
}

TEST(CraneParams, DerivedQuantities) {
  const CraneParams p = parse(kValid);
  EXPECT_NEAR(p.swing_frequency_radps(), std::sqrt(25.0 * 9.8 / (1.6 * 20.0)), 1e-12);
  EXPECT_NEAR(p.swing_amplitude_rad(0.0, 0.0), 0.0, 1e-15);
  EXPECT_NEAR(p.swing_amplitude_rad(0.01, 0.0), 0.01, 1e-15);
  EXPECT_NEAR(p.swing_amplitude_rad(0.0, 0.01 / std::sqrt(1.6 / 9.8)), 0.01, 1e-12);
}

struct BadCase {
  const char* key;
  const char* value;
  const char* expect;
};

class CraneParamsBad : public ::testing::TestWithParam<BadCase> {};

TEST_P(CraneParamsBad, ErrorNamesKeyAndValue) {
  const BadCase c = GetParam();
  try {
    parse(with(c.key, c.value));
    FAIL() << "accepted " << c.key << " = " << c.value;
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(std::string("crane.") + c.key));
    EXPECT_THAT(e.what(), HasSubstr(c.expect));
    EXPECT_GT(e.line(), 1);
  }
}

INSTANTIATE_TEST_SUITE_P(EveryField, CraneParamsBad,
                         ::testing::Values(BadCase{"trolley_mass_kg", "0", "got 0"},
                                           BadCase{"payload_mass_kg", "-5", "got -5"},
                                           BadCase{"rope_length_m", ".nan", "must be finite"},
                                           BadCase{"gravity_mps2", "98", "got 98"},
                                           BadCase{"period_s", "0", "got 0"},
                                           BadCase{"theta_max_rad", "1.2", "got 1.2"},
                                           BadCase{"force_max_n", "ten", "got 'ten'"},
                                           BadCase{"v_max_mps", "-0.3", "got -0.3"}));

TEST(CraneParams, MissingAndUnknownKeys) {
  std::string missing = kValid;
  missing.erase(missing.find("  rope_length_m"), std::string("  rope_length_m: 1.6\n").size());
  EXPECT_THROW(
      {
        try {
          parse(missing);
        } catch (const ConfigError& e) {
          EXPECT_THAT(e.what(), HasSubstr("crane.rope_length_m: required key is missing"));
          throw;
        }
      },
      ConfigError);
  EXPECT_THROW(
      {
        try {
          parse(std::string(kValid) + "  rope_lenght_m: 1.6\n");
        } catch (const ConfigError& e) {
          EXPECT_THAT(e.what(), HasSubstr("crane.yaml:10: crane.rope_lenght_m: unknown key"));
          throw;
        }
      },
      ConfigError);
}

TEST(CraneParams, FingerprintChangesWithAnyParameter) {
  const CraneParams a = parse(kValid);
  CraneParams b = a;
  EXPECT_EQ(craned::fingerprint(a), craned::fingerprint(b));
  b.rope_length_m = 1.7;
  EXPECT_NE(craned::fingerprint(a), craned::fingerprint(b));
}

}  // namespace
