// sick_cola parameters: defaults, strictness, errors naming key and value;
// and the driver's behaviour before it has any scan.
#include <gtest/gtest.h>

#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/sick/cola_scanner.hpp"
#include "craned/drivers/sick/factory.hpp"

namespace craned::drivers::sick {
namespace {

ColaScannerConfig read(const std::string& yaml) {
  auto params = config::MapReader::from_string(yaml, "scanner.yaml");
  return ColaScannerConfig::read(params);
}

/// The message of the ConfigError thrown for `yaml` ("" if none).
std::string error_of(const std::string& yaml) {
  try {
    read(yaml);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(SickConfig, DefaultsNeedOnlyTheHost) {
  const ColaScannerConfig c = read("host: 192.168.0.10\n");
  EXPECT_EQ(c.host, "192.168.0.10");
  EXPECT_EQ(c.port, 2111);
  EXPECT_DOUBLE_EQ(c.reconnect_min_s, 0.5);
  EXPECT_DOUBLE_EQ(c.reconnect_max_s, 10.0);
  EXPECT_DOUBLE_EQ(c.x_axis_angle_deg, 90.0);
  EXPECT_DOUBLE_EQ(c.expected_angle_step_deg, 0.0);
}

TEST(SickConfig, AllKeys) {
  const ColaScannerConfig c = read(
      "host: lidar\nport: 2112\nconnect_timeout_s: 1\nreply_timeout_s: 1.5\n"
      "ready_timeout_s: 40\nreconnect_min_s: 0.2\nreconnect_max_s: 5\nstale_after_s: 0.3\n"
      "silence_reconnect_s: 3\nactivate_timeout_s: 20\nrange_min_m: 0.1\nrange_max_m: 30\n"
      "x_axis_angle_deg: 0\nexpected_angle_step_deg: 0.25\nexpected_fov_deg: 190\n");
  EXPECT_EQ(c.port, 2112);
  EXPECT_DOUBLE_EQ(c.stale_after_s, 0.3);
  EXPECT_DOUBLE_EQ(c.expected_fov_deg, 190.0);
  EXPECT_DOUBLE_EQ(c.x_axis_angle_deg, 0.0);
}

TEST(SickConfig, ErrorsNameKeyAndValue) {
  EXPECT_NE(error_of("port: 2111\n").find("host"), std::string::npos);
  const std::string port = error_of("host: a\nport: 70000\n");
  EXPECT_NE(port.find("port"), std::string::npos) << port;
  EXPECT_NE(port.find("70000"), std::string::npos) << port;
  const std::string backoff = error_of("host: a\nreconnect_min_s: 2\nreconnect_max_s: 1\n");
  EXPECT_NE(backoff.find("reconnect_max_s"), std::string::npos) << backoff;
  EXPECT_NE(backoff.find("got 1"), std::string::npos) << backoff;
  const std::string silence = error_of("host: a\nstale_after_s: 1\nsilence_reconnect_s: 0.5\n");
  EXPECT_NE(silence.find("silence_reconnect_s"), std::string::npos) << silence;
  const std::string range = error_of("host: a\nrange_min_m: 5\nrange_max_m: 4\n");
  EXPECT_NE(range.find("range_max_m"), std::string::npos) << range;
  const std::string negative = error_of("host: a\nstale_after_s: -1\n");
  EXPECT_NE(negative.find("stale_after_s"), std::string::npos) << negative;
  EXPECT_NE(negative.find("-1"), std::string::npos) << negative;
  EXPECT_NE(error_of("host: \"\"\n").find("host"), std::string::npos);
}

TEST(SickConfig, UnknownKeyIsAnError) {
  const std::string e = error_of("host: a\nprot: 2111\n");
  EXPECT_NE(e.find("prot"), std::string::npos) << e;
}

TEST(SickDriver, ReadReturnsFalseBeforeAnyScan) {
  auto scanner = make_sick_cola_scanner();
  const auto params = DriverParameters::from_text("host: 127.0.0.1\n", "scanner.yaml");
  scanner->configure(params);
  RangeScan scan;
  EXPECT_FALSE(scanner->read(0, scan));
  EXPECT_FALSE(scanner->read(10 * kNsPerSecond, scan));
}

TEST(SickDriver, ActivateBeforeConfigureFails) {
  ColaScanner scanner;
  EXPECT_FALSE(scanner.activate(0).ok);
}

}  // namespace
}  // namespace craned::drivers::sick
