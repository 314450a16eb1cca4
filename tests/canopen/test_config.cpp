// Strict parameters of the CANopen drivers: every bad value names its key.
#include <gtest/gtest.h>

#include "craned/drivers/canopen/cia402_drive.hpp"
#include "craned/drivers/canopen/cia406_encoder.hpp"
#include "craned/config/config_reader.hpp"

namespace craned::drivers::canopen {
namespace {

const char* kDrive = R"(
interface: can0
node_id: 3
master_node_id: 100
mode: cst
drum_radius_m: 0.04
gear_ratio: 12.5
rated_torque_nm: 1.2
counts_per_motor_rev: 8192
max_torque_permille: 1500
quick_stop_option: 2
heartbeat_period_ms: 50
drive_consumer_timeout_ms: 200
drive_heartbeat_period_ms: 50
drive_heartbeat_timeout_ms: 200
feedback_period_ms: 5
feedback_stale_ms: 120
sync_period_ms: 0
sdo_timeout_ms: 80
enable_timeout_ms: 900
configure_pdos: true
invert_direction: true
)";

Cia402Config drive_from(const std::string& yaml) {
  auto r = config::MapReader::from_string(yaml, "drive.yaml");
  return read_cia402_config(r);
}

std::string drive_error(const std::string& yaml) {
  try {
    drive_from(yaml);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

TEST(Cia402Config, ReadsEveryKey) {
  const Cia402Config c = drive_from(kDrive);
  EXPECT_EQ(c.interface, "can0");
  EXPECT_EQ(c.node_id, 3);
  EXPECT_EQ(c.master_node_id, 100);
  EXPECT_EQ(c.mode, kModeCst);
  EXPECT_DOUBLE_EQ(c.scaling.drum_radius_m, 0.04);
  EXPECT_DOUBLE_EQ(c.scaling.gear_ratio, 12.5);
  EXPECT_DOUBLE_EQ(c.scaling.rated_torque_nm, 1.2);
  EXPECT_DOUBLE_EQ(c.scaling.counts_per_motor_rev, 8192);
  EXPECT_DOUBLE_EQ(c.scaling.direction, -1.0);
  EXPECT_EQ(c.max_torque_permille, 1500);
  EXPECT_EQ(c.heartbeat_period_ms, 50);
  EXPECT_EQ(c.drive_consumer_timeout_ms, 200);
  EXPECT_EQ(c.feedback_period_ms, 5);
  EXPECT_EQ(c.feedback_stale_ms, 120);
  EXPECT_EQ(c.sdo_timeout_ms, 80);
  EXPECT_EQ(c.enable_timeout_ms, 900);
}

TEST(Cia402Config, Defaults) {
  const Cia402Config c = drive_from(
      "interface: can0\nnode_id: 1\nmode: cst\ndrum_radius_m: 0.05\ngear_ratio: 10\n"
      "rated_torque_nm: 1\ncounts_per_motor_rev: 4096\n");
  EXPECT_EQ(c.master_node_id, 127);
  EXPECT_EQ(c.heartbeat_period_ms, 100);
  EXPECT_EQ(c.drive_consumer_timeout_ms, 350);
  EXPECT_EQ(c.quick_stop_option, 2);
  EXPECT_TRUE(c.configure_pdos);
  EXPECT_DOUBLE_EQ(c.scaling.direction, 1.0);
}

TEST(Cia402Config, CsvNeedsItsKeys) {
  const std::string csv =
      replace(replace(kDrive, "mode: cst", "mode: csv"), "max_torque_permille: 1500\n",
              "max_velocity_mps: 0.4\ncsv_mass_kg: 25\n");
  const Cia402Config c = drive_from(csv);
  EXPECT_EQ(c.mode, kModeCsv);
  EXPECT_DOUBLE_EQ(c.max_velocity_mps, 0.4);
  EXPECT_DOUBLE_EQ(c.csv_mass_kg, 25.0);
  EXPECT_NE(drive_error(replace(csv, "csv_mass_kg: 25\n", "")).find("csv_mass_kg"),
            std::string::npos);
  // A CST key in CSV mode is unknown there.
  EXPECT_NE(drive_error(csv + "max_torque_permille: 100\n").find("max_torque_permille"),
            std::string::npos);
}

TEST(Cia402Config, BadValuesNameTheKey) {
  struct Case {
    std::string from, to, key;
  };
  const Case cases[] = {
      {"node_id: 3", "node_id: 0", "node_id"},
      {"node_id: 3", "node_id: 128", "node_id"},
      {"master_node_id: 100", "master_node_id: 3", "master_node_id"},
      {"mode: cst", "mode: torque", "mode"},
      {"drum_radius_m: 0.04", "drum_radius_m: -0.04", "drum_radius_m"},
      {"gear_ratio: 12.5", "gear_ratio: 0", "gear_ratio"},
      {"rated_torque_nm: 1.2", "rated_torque_nm: .nan", "rated_torque_nm"},
      {"counts_per_motor_rev: 8192", "counts_per_motor_rev: 0", "counts_per_motor_rev"},
      {"quick_stop_option: 2", "quick_stop_option: 9", "quick_stop_option"},
      {"drive_consumer_timeout_ms: 200", "drive_consumer_timeout_ms: 90",
       "drive_consumer_timeout_ms"},
      {"drive_heartbeat_timeout_ms: 200", "drive_heartbeat_timeout_ms: 60",
       "drive_heartbeat_timeout_ms"},
      {"feedback_stale_ms: 120", "feedback_stale_ms: 8", "feedback_stale_ms"},
      {"interface: can0", "interface: a-name-longer-than-15", "interface"},
      {"sdo_timeout_ms: 80", "sdo_timeout_ms: fast", "sdo_timeout_ms"},
  };
  for (const Case& c : cases) {
    const std::string err = drive_error(replace(kDrive, c.from, c.to));
    EXPECT_NE(err.find(c.key), std::string::npos) << c.to << " -> '" << err << "'";
  }
  EXPECT_NE(drive_error(std::string(kDrive) + "node: 4\n").find("node"), std::string::npos)
      << "unknown key";
  EXPECT_NE(drive_error(replace(kDrive, "interface: can0\n", "")).find("interface"),
            std::string::npos);
}

TEST(Cia406Config, ReadsAndChecks) {
  const std::string yaml =
      "interface: can0\nnode_id: 2\nsteps_per_rev: 4096\nzero_offset_counts: 1000\ndirection: -1\n"
      "max_rate_radps: 3\ncyclic_period_ms: 10\nstale_ms: 100\n";
  auto r = config::MapReader::from_string(yaml, "enc.yaml");
  const Cia406Config c = read_cia406_config(r);
  EXPECT_EQ(c.node_id, 2);
  EXPECT_EQ(c.scaling.steps_per_rev, 4096U);
  EXPECT_EQ(c.scaling.total_range, 4096U) << "defaults to steps_per_rev";
  EXPECT_EQ(c.scaling.zero_offset_counts, 1000U);
  EXPECT_EQ(c.scaling.direction, -1);
  EXPECT_DOUBLE_EQ(c.max_rate_radps, 3.0);
  const auto error = [](const std::string& y) {
    try {
      auto rr = config::MapReader::from_string(y, "enc.yaml");
      read_cia406_config(rr);
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error(replace(yaml, "direction: -1", "direction: 0")).find("direction"),
            std::string::npos);
  EXPECT_NE(error(replace(yaml, "zero_offset_counts: 1000", "zero_offset_counts: 5000"))
                .find("zero_offset_counts"),
            std::string::npos);
  EXPECT_NE(error(replace(yaml, "stale_ms: 100", "stale_ms: 15")).find("stale_ms"),
            std::string::npos);
  EXPECT_NE(error(replace(yaml, "max_rate_radps: 3", "max_rate_radps: 0")).find("max_rate_radps"),
            std::string::npos);
  EXPECT_NE(error(yaml + "total_range: 100\n").find("total_range"), std::string::npos);
}

}  // namespace
}  // namespace craned::drivers::canopen
