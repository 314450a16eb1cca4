// Strict parameters of the CANopen drivers: every bad value names its key.
#include <gtest/gtest.h>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/canopen/cia402_drive.hpp"
#include "craned/drivers/canopen/cia406_encoder.hpp"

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
  return read_cia402_config(r, 0.05);  // a 20 Hz loop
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

TEST(Cia402Config, TheStallTimeoutsFollowTheLoopPeriod) {
  const std::string base =
      "interface: can0\nnode_id: 1\nmode: cst\ndrum_radius_m: 0.05\ngear_ratio: 10\n"
      "rated_torque_nm: 1\ncounts_per_motor_rev: 4096\n";
  const auto at = [&](const std::string& extra, double period_s) {
    auto r = config::MapReader::from_string(base + extra, "drive.yaml");
    return read_cia402_config(r, period_s);
  };
  const auto error_at = [&](const std::string& extra, double period_s) -> std::string {
    try {
      at(extra, period_s);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  // Defaults at 20 Hz: RPDO timeout 3 periods, heartbeat 2, consumer 7; quick stop on abort.
  Cia402Config c = at("", 0.05);
  EXPECT_EQ(c.rpdo_timeout_ms, 150);
  EXPECT_EQ(c.heartbeat_period_ms, 100);
  EXPECT_EQ(c.drive_consumer_timeout_ms, 350);
  EXPECT_EQ(c.abort_connection_option, 3);
  EXPECT_EQ(c.quick_stop_decel_mps2, 0.0) << "not written unless configured";
  // ... and they scale with another loop (10 Hz).
  c = at("", 0.1);
  EXPECT_EQ(c.rpdo_timeout_ms, 300);
  EXPECT_EQ(c.heartbeat_period_ms, 200);
  EXPECT_EQ(c.drive_consumer_timeout_ms, 700);
  // Bounds: 2 .. 20 periods (100 .. 1000 ms at 20 Hz); 0 never switches it off.
  for (const char* bad : {"rpdo_timeout_ms: 99", "rpdo_timeout_ms: 1001", "rpdo_timeout_ms: 0"}) {
    EXPECT_NE(error_at(std::string(bad) + "\n", 0.05).find("rpdo_timeout_ms"), std::string::npos)
        << bad;
  }
  EXPECT_EQ(at("rpdo_timeout_ms: 100\n", 0.05).rpdo_timeout_ms, 100);
  EXPECT_EQ(at("rpdo_timeout_ms: 1000\n", 0.05).rpdo_timeout_ms, 1000);
  EXPECT_NE(error_at("rpdo_timeout_ms: 150\n", 0.1).find("at least 0.2 s"), std::string::npos);
  EXPECT_NE(error_at("drive_consumer_timeout_ms: 1500\n", 0.05).find("drive_consumer_timeout_ms"),
            std::string::npos);
  // The heartbeat goes out from the loop: at most once a cycle, up to a cycle late.
  EXPECT_NE(error_at("heartbeat_period_ms: 100\ndrive_consumer_timeout_ms: 199\n", 0.05)
                .find("drive_consumer_timeout_ms"),
            std::string::npos);
  EXPECT_EQ(at("heartbeat_period_ms: 100\ndrive_consumer_timeout_ms: 200\n", 0.05)
                .drive_consumer_timeout_ms,
            200);
  EXPECT_NE(error_at("heartbeat_period_ms: 20\ndrive_consumer_timeout_ms: 100\n", 0.05)
                .find("heartbeat_period_ms + 2 loop periods"),
            std::string::npos);
  // 0x6007: no action is refused, by name.
  EXPECT_NE(error_at("abort_connection_option: 0\n", 0.05).find("no action"), std::string::npos);
  EXPECT_NE(error_at("abort_connection_option: 4\n", 0.05).find("abort_connection_option"),
            std::string::npos);
  EXPECT_EQ(at("abort_connection_option: 1\n", 0.05).abort_connection_option, 1);
  EXPECT_NE(error_at("quick_stop_decel_mps2: 0\n", 0.05).find("quick_stop_decel_mps2"),
            std::string::npos);
  EXPECT_DOUBLE_EQ(at("quick_stop_decel_mps2: 0.4\n", 0.05).quick_stop_decel_mps2, 0.4);
  // Without the loop's period nothing can be checked: refused.
  EXPECT_FALSE(error_at("", 0.0).empty());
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
