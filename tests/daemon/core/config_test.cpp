// Every bad-configuration case of the daemon's reader and of build_system():
// each must be a config::ConfigError whose message names the file, the line,
// the key path and (where there is one) the offending value.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "craned/controllers/crane_file.hpp"
#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/drivers/sim/lidar.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "test_config.hpp"

namespace craned::daemon {
namespace {

using testing::ConfigFixture;
using ::testing::HasSubstr;

/// Loads (and builds, for the driver/model cases) and returns the error.
config::ConfigError expect_error(const ConfigFixture& f, bool build = false) {
  const std::string file = f.write();
  try {
    const DaemonConfig c = load_daemon_config(file);
    if (build) build_system(c);
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(file)) << "the message names the file";
    EXPECT_GT(e.line(), 0) << e.what();
    return e;
  }
  ADD_FAILURE() << "no ConfigError";
  return config::ConfigError("", 0, "");
}

TEST(DaemonConfig, TheDefaultConfigurationIsValidAndBuilds) {
  ConfigFixture f;
  const DaemonConfig c = f.load();
  EXPECT_EQ(c.normal_kind, "mpc");
  EXPECT_EQ(c.braking_kind, "optimal");
  ASSERT_TRUE(c.startup_goto_m.has_value());
  EXPECT_DOUBLE_EQ(*c.startup_goto_m, 1.8);
  EXPECT_TRUE(c.drivers.swing_sensor.is_sim());
  ASSERT_TRUE(c.world.has_value());
  ASSERT_EQ(c.world->obstacles.size(), 1u);
  EXPECT_DOUBLE_EQ(c.world->obstacles[0].x_m - 0.5 * c.world->obstacles[0].length_m, 1.2);
  EXPECT_DOUBLE_EQ(c.loop.period_s, 0.05);
  EXPECT_EQ(c.loop.staleness.swing_sensor.max_stale_cycles, 3);
  EXPECT_EQ(c.dds.crane_id, "crane-1");
  const DaemonSystem s = build_system(c);
  EXPECT_NE(s.world, nullptr);
  EXPECT_NE(s.safety, nullptr);
}

TEST(DaemonConfig, TheShippedFileAndItsLearnedModelMatch) {
  // config/safe-distance.yaml is committed; its fingerprints must match.
  const std::string file = testing::source_path("config/craned.yaml");
  const DaemonConfig c = load_daemon_config(file);
  ASSERT_TRUE(std::filesystem::exists(c.safety.safe_distance.file)) << c.safety.safe_distance.file;
  const DaemonSystem s = build_system(c);
  // The nominal controller is given the rails' travel limits (travel:).
  EXPECT_EQ(s.safety->travel_limits(), std::make_pair(c.travel.x_min_m, c.travel.x_max_m));
}

TEST(DaemonConfig, BothShippedConfigsNameTheOneCraneFile) {
  // craned.yaml and craned-hw.yaml name config/crane.yaml (crane_config)
  // instead of copying its sections: the values are those of that file.
  // craned-hw.yaml names its DDS Security files in /etc/craned/security, which
  // must exist: it is read here from a folder of links to config/ in which the
  // security folder is one of (empty) files.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("craned-shipped-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "security");
  for (const auto& e : fs::directory_iterator(testing::source_path("config"))) {
    fs::create_symlink(e.path(), dir / e.path().filename());
  }
  std::ifstream in(testing::source_path("config/craned-hw.yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string hw = text.str();
  const std::string from = "/etc/craned/security/";
  for (auto at = hw.find(from); at != std::string::npos; at = hw.find(from, at)) {
    const auto end = hw.find_first_of(" \n#", at);
    std::ofstream(dir / "security" / hw.substr(at + from.size(), end - at - from.size()));
    hw.replace(at, from.size(), (dir / "security").string() + "/");
  }
  fs::remove(dir / "craned-hw.yaml");
  std::ofstream(dir / "craned-hw.yaml") << hw;

  const CraneFile crane = load_crane_file(testing::source_path("config/crane.yaml"));
  for (const fs::path& name :
       {fs::path(testing::source_path("config/craned.yaml")), dir / "craned-hw.yaml"}) {
    const DaemonConfig c = load_daemon_config(name.string());
    EXPECT_EQ(std::filesystem::weakly_canonical(c.crane_file),
              std::filesystem::weakly_canonical(testing::source_path("config/crane.yaml")))
        << name;
    EXPECT_EQ(fingerprint(c.crane), fingerprint(crane.crane)) << name;
    for (const char* kind : {"optimal", "paper", "ua", "mpc"}) {
      EXPECT_EQ(fingerprint(kind, *c.controllers), fingerprint(kind, *crane.controllers))
          << name << " " << kind;
    }
  }
}

// The loop sends the controllers' command as a force or as a speed
// setpoint, by crane.drive.mode: a trolley drive of the other mode would
// refuse every command, so it is a configuration error naming the driver's
// mode and the crane's.
TEST(DaemonConfig, TheTrolleyDrivesModeMustBeTheCranes) {
  ConfigFixture f;
  YAML::Node drive = f.crane()["crane"]["drive"];
  drive["mode"] = "velocity";
  drive["speed_lag_s"] = 0.05;
  drive["accel_limit_mps2"] = 0.4;
  drive["jerk_limit_mps3"] = 100.0;
  f.root()["drivers"]["trolley_drive"]["parameters"]["mode"] = "force";
  const config::ConfigError e = expect_error(f);
  EXPECT_EQ(e.key_path(), "drivers.trolley_drive.parameters.mode");
  EXPECT_THAT(e.what(), HasSubstr("velocity mode (crane.drive.mode)"));
  EXPECT_THAT(e.what(), HasSubstr("must run in velocity"));
  // A CANopen drive: cst is the force mode, csv the velocity mode.
  ConfigFixture hw;
  YAML::Node td = hw.root()["drivers"]["trolley_drive"];
  td["type"] = "canopen_cia402";
  td["parameters"] = YAML::Node(YAML::NodeType::Map);
  td["parameters"]["mode"] = "csv";
  const config::ConfigError e2 = expect_error(hw);
  EXPECT_EQ(e2.key_path(), "drivers.trolley_drive.parameters.mode");
  EXPECT_THAT(e2.what(), HasSubstr("must run in cst"));
}

TEST(DaemonConfig, TheStopMonitorsStateDirectoryIsOptionalResolvedAndStrict) {
  {
    ConfigFixture f;
    EXPECT_EQ(f.load().stop_state_directory, "") << "the demo: in memory only";
  }
  {
    ConfigFixture f;
    f.root()["stop_monitor"]["state_directory"] = "state";
    EXPECT_EQ(f.load().stop_state_directory, f.dir().file("state"));
    f.root()["stop_monitor"]["state_directory"] = "/var/lib/craned";
    EXPECT_EQ(f.load().stop_state_directory, "/var/lib/craned");
  }
  {
    ConfigFixture f;
    f.root()["stop_monitor"]["state_dir"] = "/var/lib/craned";
    EXPECT_THAT(expect_error(f).what(), HasSubstr("stop_monitor"));
  }
  {
    ConfigFixture f;
    f.root()["stop_monitor"]["state_directory"] = "";
    EXPECT_THAT(expect_error(f).what(), HasSubstr("stop_monitor.state_directory"));
  }
}

TEST(DaemonConfig, TheCraneFileIsReadFromTheNamedPath) {
  ConfigFixture f;
  f.crane()["crane"]["rope_length_m"] = 2.5;
  const DaemonConfig c = f.load();
  EXPECT_DOUBLE_EQ(c.crane.rope_length_m, 2.5);
  EXPECT_EQ(c.crane_file, f.crane_file());
}

// The learned model covers one rope length: a hoist whose range goes beyond
// it is refused (--check-config too: load + build_system), a hoist locked at
// that length is accepted, and no hoist is today's fixed rope.
TEST(DaemonConfig, AHoistRangeTheLearnedModelDoesNotCoverIsRefused) {
  {
    ConfigFixture f;
    YAML::Node h = f.crane()["crane"]["hoist"];
    h["min_length_m"] = 1.0;
    h["max_length_m"] = 8.0;
    h["speed_max_mps"] = 0.5;
    h["accel_max_mps2"] = 0.5;
    const config::ConfigError e = expect_error(f);
    EXPECT_THAT(e.what(), HasSubstr("crane_config: the crane file"));
    EXPECT_THAT(e.what(), HasSubstr("hoist (crane.hoist) of range [1, 8] m"));
    EXPECT_THAT(e.what(), HasSubstr("covers only the one rope length crane.rope_length_m = 1.6 m"));
  }
  {
    ConfigFixture f;
    YAML::Node h = f.crane()["crane"]["hoist"];
    h["min_length_m"] = 1.6;
    h["max_length_m"] = 1.6;
    h["speed_max_mps"] = 0.5;
    h["accel_max_mps2"] = 0.5;
    const DaemonConfig c = f.load();
    EXPECT_TRUE(c.crane.hoist.configured);
    const DaemonSystem s = build_system(c);
    EXPECT_NE(s.safety, nullptr);
  }
  {
    ConfigFixture f;
    EXPECT_FALSE(f.load().crane.hoist.configured);
  }
}

// craned.yaml hoist: the rope length input, strictly.
TEST(DaemonConfig, TheHoistSectionIsStrict) {
  const auto crane_hoist = [](ConfigFixture& f, double lo, double hi) {
    YAML::Node h = f.crane()["crane"]["hoist"];
    h["min_length_m"] = lo;
    h["max_length_m"] = hi;
    h["speed_max_mps"] = 0.5;
    h["accel_max_mps2"] = 0.5;
  };
  const auto section = [](ConfigFixture& f) {
    YAML::Node h = f.root()["hoist"];
    h["sensor"]["type"] = "sim";
    h["covered_tolerance_m"] = 0.05;
    h["margin_m"] = 0.01;
  };
  {  // accepted: a range within the model's length +- the tolerance
    ConfigFixture f;
    crane_hoist(f, 1.55, 1.65);
    section(f);
    const DaemonConfig c = f.load();
    EXPECT_TRUE(c.hoist.enabled);
    ASSERT_TRUE(c.drivers.rope_length_sensor.has_value());
    EXPECT_EQ(c.drivers.rope_length_sensor->key_path, "hoist.sensor");
    EXPECT_EQ(c.hoist.staleness.max_stale_cycles, c.loop.staleness.swing_sensor.max_stale_cycles);
    const DaemonSystem s = build_system(c);
    EXPECT_NE(s.rope_length_sensor, nullptr);
  }
  {  // beyond the tolerance: refused
    ConfigFixture f;
    crane_hoist(f, 1.5, 1.65);
    section(f);
    EXPECT_THAT(expect_error(f).what(), HasSubstr("+- hoist.covered_tolerance_m = 0.05 m"));
  }
  {  // a rope length input without the crane's hoist
    ConfigFixture f;
    section(f);
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("hoist: a rope length input needs the crane's hoist (crane.hoist"));
  }
  {  // a tolerance beyond a tenth of the rope
    ConfigFixture f;
    crane_hoist(f, 1.6, 1.6);
    section(f);
    f.root()["hoist"]["covered_tolerance_m"] = 0.2;
    EXPECT_THAT(expect_error(f).what(), HasSubstr("hoist.covered_tolerance_m"));
  }
  {  // missing and unknown keys
    ConfigFixture f;
    crane_hoist(f, 1.6, 1.6);
    section(f);
    f.root()["hoist"].remove("margin_m");
    EXPECT_THAT(expect_error(f).what(), HasSubstr("hoist.margin_m: required key is missing"));
    section(f);
    f.root()["hoist"]["covered"] = 1;
    EXPECT_THAT(expect_error(f).what(), HasSubstr("hoist.covered: unknown key"));
  }
  {  // a driver type that is not built in (build_system)
    ConfigFixture f;
    crane_hoist(f, 1.6, 1.6);
    section(f);
    f.root()["hoist"]["sensor"]["type"] = "laser";
    EXPECT_THAT(expect_error(f, /*build=*/true).what(), HasSubstr("hoist.sensor.type"));
  }
}

TEST(DaemonConfig, ARelativeCraneFileIsRelativeToTheNamingFile) {
  ConfigFixture f;
  std::filesystem::create_directory(f.dir().file("sub"));
  std::filesystem::rename(f.crane_file(), f.dir().file("sub/my-crane.yaml"));
  f.root()["crane_config"] = "sub/my-crane.yaml";
  const std::string file = f.dir().file("craned.yaml");
  std::ofstream(file) << f.text();  // not write(): that would write crane.yaml again
  const DaemonConfig c = load_daemon_config(file);
  EXPECT_EQ(c.crane_file, f.dir().file("sub/my-crane.yaml"));
}

TEST(DaemonConfig, AMissingCraneFileIsAnErrorOnCraneConfig) {
  ConfigFixture f;
  f.root()["crane_config"] = "no-such-crane.yaml";
  const config::ConfigError e = expect_error(f);
  EXPECT_EQ(e.key_path(), "crane_config");
  EXPECT_THAT(e.what(), HasSubstr("crane_config: 'no-such-crane.yaml': no such file"));
}

TEST(DaemonConfig, ASectionOfTheCraneFileDefinedAgainIsADuplicate) {
  for (const char* section : kCraneFileSections) {
    ConfigFixture f;
    f.root()[section] = f.crane()[section];
    const config::ConfigError e = expect_error(f);
    EXPECT_EQ(e.key_path(), section);
    EXPECT_THAT(e.what(), HasSubstr(std::string(section) + ": duplicate definition"));
    EXPECT_THAT(e.what(), HasSubstr("crane_config"));
  }
}

TEST(DaemonConfig, ErrorsInTheCraneFileNameItsLineAndTheNamingFile) {
  struct Case {
    const char* section;
    const char* key;
    const char* value;
    const char* expect;
  };
  const Case cases[] = {
      {"crane", "rope_length_m", "[1, 2]", "crane.rope_length_m: must be a number"},
      {"crane", "bogus_key", "1", "crane.bogus_key: unknown key"},
      {"positioning_mpc", "bogus_key", "1", "positioning_mpc.bogus_key: unknown key"},
      {"braking_mpc", "swing_margin_rad", "-1", "braking_mpc.swing_margin_rad"},
  };
  for (const Case& c : cases) {
    ConfigFixture f;
    f.crane()[c.section][c.key] = YAML::Load(c.value);
    const std::string file = f.write();
    try {
      load_daemon_config(file);
      ADD_FAILURE() << "no error for " << c.section << "." << c.key;
    } catch (const config::ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr(f.crane_file() + ":")) << "names the crane file";
      EXPECT_THAT(e.what(), HasSubstr(c.expect));
      EXPECT_THAT(e.what(), HasSubstr("(crane file named by " + file + ":"));
      EXPECT_THAT(e.what(), HasSubstr(": crane_config)"));
      EXPECT_GT(e.line(), 0);
    }
  }
  {
    // Anything but the five sections in the crane file is an unknown key.
    ConfigFixture f;
    f.crane()["controllers"]["normal"] = "mpc";
    const std::string file = f.write();
    EXPECT_THROW(
        {
          try {
            load_daemon_config(file);
          } catch (const config::ConfigError& e) {
            EXPECT_THAT(e.what(), HasSubstr("controllers: unknown key"));
            throw;
          }
        },
        config::ConfigError);
  }
  {
    ConfigFixture f;
    f.crane().remove("uniform_acceleration");
    const std::string file = f.write();
    EXPECT_THROW(load_daemon_config(file), config::ConfigError);
  }
}

TEST(DaemonConfig, TheScannersMountIsConfiguredOnceAndUsedByPerceptionAndTheSimLidar) {
  ConfigFixture f;
  f.root()["drivers"]["range_scanners"][0]["mount"]["x_offset_m"] = 0.25;
  f.root()["drivers"]["range_scanners"][0]["mount"]["yaw_rad"] = 0.01;
  const DaemonConfig c = f.load();
  ASSERT_EQ(c.drivers.range_scanners.size(), 2u);  // front and rear
  ASSERT_TRUE(c.drivers.range_scanners[0].mount.has_value());
  EXPECT_DOUBLE_EQ(c.drivers.range_scanners[0].mount->x_offset_m, 0.25);
  EXPECT_FALSE(c.drivers.swing_sensor.mount.has_value());
  const DaemonSystem s = build_system(c);
  ASSERT_EQ(s.detectors.size(), 2u);
  EXPECT_DOUBLE_EQ(s.detectors[0]->config().mount.x_offset_m, 0.25);
  EXPECT_DOUBLE_EQ(s.detectors[0]->config().mount.yaw_rad, 0.01);
  EXPECT_NEAR(s.detectors[1]->config().mount.yaw_rad, 3.14159265, 1e-9);  // each its own
  EXPECT_NEAR(dynamic_cast<const drivers::sim::SimLidar*>(s.range_scanners[1].get())
                  ->config()
                  .mount.yaw_rad,
              3.14159265, 1e-9);
  const auto* lidar = dynamic_cast<const drivers::sim::SimLidar*>(s.range_scanners[0].get());
  ASSERT_NE(lidar, nullptr);
  EXPECT_DOUBLE_EQ(lidar->config().mount.x_offset_m, 0.25);
  EXPECT_DOUBLE_EQ(lidar->config().mount.yaw_rad, 0.01);
}

TEST(DaemonConfig, TheScannersMountGivenTwiceIsAnError) {
  for (const char* key : drivers::kScannerMountKeys) {
    {
      ConfigFixture f;
      f.root()["perception"][key] = 0.0;
      const config::ConfigError e = expect_error(f);
      EXPECT_EQ(e.key_path(), std::string("perception.") + key);
      EXPECT_THAT(e.what(), HasSubstr("configured once, as drivers.range_scanners[i].mount"));
    }
    {
      ConfigFixture f;
      f.root()["drivers"]["range_scanners"][0]["parameters"][key] = 0.0;
      const config::ConfigError e = expect_error(f, true);
      EXPECT_EQ(e.key_path(), std::string("drivers.range_scanners[0].parameters.") + key);
      EXPECT_THAT(e.what(), HasSubstr("configured once, as drivers.range_scanners[i].mount"));
    }
  }
}

TEST(DaemonConfig, TheScannersMountIsRequiredKeyByKey) {
  {
    ConfigFixture f;
    f.root()["drivers"]["range_scanners"][0].remove("mount");
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.range_scanners[0].mount: required key is missing"));
  }
  for (const char* key : drivers::kScannerMountKeys) {
    ConfigFixture f;
    f.root()["drivers"]["range_scanners"][0]["mount"].remove(key);
    EXPECT_THAT(expect_error(f).what(), HasSubstr(std::string("drivers.range_scanners[0].mount.") +
                                                  key + ": required key is missing"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"]["range_scanners"][0]["mount"]["yaw_rad"] = 7;
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.range_scanners[0].mount.yaw_rad: must be in"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"]["range_scanners"][0]["mount"]["z_offset_m"] = 1;
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.range_scanners[0].mount.z_offset_m: unknown key"));
  }
  {
    // Only a scanner has a mount.
    ConfigFixture f;
    f.root()["drivers"]["swing_sensor"]["mount"] =
        f.root()["drivers"]["range_scanners"][0]["mount"];
    EXPECT_THAT(expect_error(f).what(), HasSubstr("drivers.swing_sensor.mount: unknown key"));
  }
}

TEST(DaemonConfig, RangeScannersIsANonEmptyListOfUniquelyNamedScanners) {
  {
    ConfigFixture f;  // the old single key
    f.root()["drivers"]["range_scanner"] = f.root()["drivers"]["range_scanners"][0];
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.range_scanner: is now drivers.range_scanners, a list"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"]["range_scanners"] = YAML::Node(YAML::NodeType::Sequence);
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.range_scanners: must list 1 to 4 scanners, got 0"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"]["range_scanners"][1]["name"] = "front";
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.range_scanners[1].name: 'front' is already the name of "
                          "drivers.range_scanners[0]"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"]["range_scanners"][1].remove("name");
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.range_scanners[1].name: required key is missing"));
  }
  {
    // The second entry's parameters are its own (and checked as such).
    ConfigFixture f;
    f.root()["drivers"]["range_scanners"][1]["parameters"]["colour"] = 1;
    EXPECT_THAT(expect_error(f, true).what(),
                HasSubstr("drivers.range_scanners[1].parameters.colour: unknown key"));
  }
}

TEST(DaemonConfig, UnknownKeyAtTheRoot) {
  ConfigFixture f;
  f.root()["colour"] = "blue";
  EXPECT_THAT(expect_error(f).what(), HasSubstr("colour: unknown key"));
}

TEST(DaemonConfig, UnknownKeyInEachOfTheDaemonsSections) {
  const char* sections[] = {"controllers", "startup",    "drivers",      "loop",
                            "travel",      "estimator",  "perception",   "world",
                            "dds",         "supervisor", "safe_distance"};
  for (const char* s : sections) {
    ConfigFixture f;
    f.root()[s]["bogus_key"] = 1;
    const config::ConfigError e = expect_error(f);
    EXPECT_THAT(e.what(), HasSubstr(std::string(s) + ".bogus_key: unknown key")) << s;
  }
}

TEST(DaemonConfig, UnknownKeyDeeperDown) {
  {
    ConfigFixture f;
    f.root()["drivers"]["swing_sensor"]["colour"] = 1;
    EXPECT_THAT(expect_error(f).what(), HasSubstr("drivers.swing_sensor.colour: unknown key"));
  }
  {
    ConfigFixture f;
    f.root()["loop"]["staleness"]["range_scanner"]["colour"] = 1;
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("loop.staleness.range_scanner.colour: unknown key"));
  }
  {
    ConfigFixture f;
    f.root()["loop"]["plausibility"]["colour"] = 1;
    EXPECT_THAT(expect_error(f).what(), HasSubstr("loop.plausibility.colour: unknown key"));
  }
  {
    // Inside a driver's parameters: the driver's own configure() rejects it.
    ConfigFixture f;
    f.root()["drivers"]["trolley_drive"]["parameters"]["colour"] = 1;
    EXPECT_THAT(expect_error(f, true).what(), HasSubstr("drivers.trolley_drive.parameters.colour"));
  }
}

TEST(DaemonConfig, WrongTypes) {
  {
    ConfigFixture f;
    f.root()["loop"]["priority"] = "high";
    const config::ConfigError e = expect_error(f);
    EXPECT_THAT(e.what(), HasSubstr("loop.priority: must be an integer, got 'high'"));
  }
  {
    ConfigFixture f;
    f.root()["travel"]["x_max_m"] = "far";
    EXPECT_THAT(expect_error(f).what(), HasSubstr("travel.x_max_m: must be a number, got 'far'"));
  }
  {
    ConfigFixture f;
    f.root()["loop"] = 5;
    EXPECT_THAT(expect_error(f).what(), HasSubstr("loop: must be a mapping"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"]["swing_sensor"]["parameters"] = "none";
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.swing_sensor.parameters: must be a mapping"));
  }
}

TEST(DaemonConfig, DelayCompensationIsCheckedKeyByKey) {
  struct Case {
    const char* key;
    const char* value;
    const char* expect;
  };
  const Case cases[] = {
      {"actuation_delay_s", "-0.001",
       "loop.delay_compensation.actuation_delay_s: must be in [0, 0.1], got -0.001"},
      {"actuation_delay_s", "0.05",
       "loop.delay_compensation.actuation_delay_s: = 0.050000 s must be below loop.period_s"},
      {"max_horizon_s", "0", "loop.delay_compensation.max_horizon_s: must be in (0, 0.5], got 0"},
      {"enabled", "sometimes",
       "loop.delay_compensation.enabled: must be true or false, got 'sometimes'"},
      {"colour", "1", "loop.delay_compensation.colour: unknown key"},
  };
  for (const Case& c : cases) {
    ConfigFixture f;
    f.root()["loop"]["delay_compensation"][c.key] = YAML::Load(c.value);
    EXPECT_THAT(expect_error(f).what(), HasSubstr(c.expect)) << c.key << " = " << c.value;
  }
  {
    ConfigFixture f;
    f.root()["loop"]["delay_compensation"].remove("actuation_delay_s");
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("loop.delay_compensation.actuation_delay_s: required key is missing"));
  }
  {
    ConfigFixture f;
    f.root()["loop"]["delay_compensation"]["actuation_delay_s"] = 0.004;
    const DaemonConfig c = f.load();
    EXPECT_DOUBLE_EQ(c.loop.delay_compensation.actuation_delay_s, 0.004);
    EXPECT_TRUE(c.loop.delay_compensation.enabled);
  }
}

TEST(DaemonConfig, OutOfRangeValues) {
  struct Case {
    const char* section;
    const char* key;
    const char* value;
    const char* expect;
  };
  const Case cases[] = {
      {"loop", "priority", "120", "loop.priority: must be in [0, 99], got 120"},
      {"loop", "cpu", "-2", "loop.cpu: must be in [-1, 1023], got -2"},
      {"loop", "overrun_fault_count", "0", "loop.overrun_fault_count: must be in [1, 10]"},
      {"loop", "period_s", "0.02", "loop.period_s: = 0.020000 s must equal crane.period_s"},
      {"estimator", "angle_noise_rad", "0", "estimator.angle_noise_rad: must be in (0, 0.1]"},
      {"startup", "goto_m", "7.5", "startup.goto_m: must be in [-0.5, 3], got 7.5"},
      {"loop", "controller_fault_cycles", "0",
       "loop.controller_fault_cycles: must be in [1, 10], got 0"},
      {"loop", "controller_fault_cycles", "11",
       "loop.controller_fault_cycles: must be in [1, 10], got 11"},
      {"loop", "overrun_fault_count", "11", "loop.overrun_fault_count: must be in [1, 10], got 11"},
      {"travel", "x_max_m", "-1", "travel.x_max_m: must be greater than x_min_m"},
      {"dds", "domain_id", "400", "dds.domain_id: must be in [0, 230], got 400"},
  };
  for (const Case& c : cases) {
    ConfigFixture f;
    f.root()[c.section][c.key] = YAML::Load(c.value);
    EXPECT_THAT(expect_error(f).what(), HasSubstr(c.expect)) << c.section << "." << c.key;
  }
  {
    ConfigFixture f;
    f.root()["loop"]["staleness"]["swing_sensor"]["max_age_s"] = 0;
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("loop.staleness.swing_sensor.max_age_s: must be in (0, 10], got 0"));
  }

  {
    ConfigFixture f;
    f.root()["loop"]["plausibility"]["max_speed_mps"] = 0.2;  // below crane.v_max_mps 0.3
    EXPECT_THAT(expect_error(f).what(), HasSubstr("must exceed crane.v_max_mps"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"]["swing_sensor"]["parameters"]["sample_period_s"] = -1;
    EXPECT_THAT(expect_error(f, true).what(),
                HasSubstr("drivers.swing_sensor.parameters.sample_period_s"));
  }
}

// Issue 9, item 5: the values that would switch safety off are refused, each
// with its field and value.
TEST(DaemonConfig, CeilingsThatKeepTheMonitorsSafe) {
  struct Case {
    const char* path;  // a.b.c
    const char* value;
    const char* expect;
  };
  const Case cases[] = {
      {"loop.staleness.swing_sensor.max_age_s", "10",
       "loop.staleness.swing_sensor.max_age_s: must be at most 5 loop periods (0.250000 s)"},
      {"loop.staleness.trolley_drive.max_age_s", "0.3",
       "loop.staleness.trolley_drive.max_age_s: must be at most 5 loop periods"},
      {"loop.staleness.range_scanner.max_stale_cycles", "1000",
       "loop.staleness.range_scanner.max_stale_cycles: must be in [1, 10], got 1000"},
      {"loop.plausibility.max_speed_mps", "100",
       "max_speed_mps = 100.000000 must be at most 2 x crane.v_max_mps = 0.600000"},
      {"loop.plausibility.max_swing_rad", "1.2",
       "max_swing_rad = 1.200000 must be at most 0.5 rad"},
      {"loop.plausibility.max_swing_step_rad", "0.4",
       "max_swing_step_rad = 0.400000 must be at most max_swing_rad = 0.350000"},
  };
  for (const Case& c : cases) {
    ConfigFixture f;
    std::string path = c.path;
    YAML::Node node = f.root();
    std::vector<std::string> keys;
    for (std::size_t at = 0, dot; at <= path.size(); at = dot + 1) {
      dot = path.find('.', at);
      if (dot == std::string::npos) dot = path.size();
      keys.push_back(path.substr(at, dot - at));
    }
    YAML::Node parent = f.root();
    for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
      if (!parent[keys[i]]) {
        parent[keys[i]] = YAML::Node(YAML::NodeType::Map);
        if (keys[i] == "swing_sensor" || keys[i] == "trolley_drive" || keys[i] == "range_scanner") {
          parent[keys[i]]["max_age_s"] = 0.05;
          parent[keys[i]]["max_stale_cycles"] = 3;
        }
      }
      parent.reset(parent[keys[i]]);
    }
    parent[keys.back()] = YAML::Load(c.value);
    EXPECT_THAT(expect_error(f).what(), HasSubstr(c.expect)) << c.path;
  }
}

TEST(DaemonConfig, ALookAheadShorterThanTheLargestZoneIsRefused) {
  // The issue's case: 0.3 m, shorter than the zone; it collided.
  ConfigFixture f;
  f.root()["perception"]["look_ahead_m"] = 0.3;
  const DaemonConfig c = f.load();
  try {
    build_system(c);
    FAIL() << "accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(":" + std::to_string(c.look_ahead_line) +
                                    ": perception.look_ahead_m: = 0.3 m is shorter than the "
                                    "largest danger zone the learned model can produce"));
  }
  // The shipped one is far longer than the zone (about 0.6 m).
  ConfigFixture shipped;
  const DaemonConfig ok = shipped.load();
  const DaemonSystem s = build_system(ok);
  const double zone = largest_zone_m(ok, *s.safety);
  EXPECT_GT(zone, 0.3);
  EXPECT_LT(zone, ok.perception.look_ahead_m);
}

TEST(DaemonConfig, StartupGotoNeedsArmedAndTheCraneConfigHasNoStartup) {
  {
    ConfigFixture f;
    f.root()["startup"].remove("armed");
    EXPECT_THAT(expect_error(f).what(), HasSubstr("startup.goto_m: needs startup.armed: true"));
  }
  {
    ConfigFixture f;
    f.root().remove("startup");
    const DaemonConfig c = f.load();
    EXPECT_FALSE(c.startup_armed) << "the default: latched";
    EXPECT_FALSE(c.startup_goto_m.has_value());
  }
  {
    ConfigFixture f;
    f.root()["startup"]["armed"] = "yes please";
    EXPECT_THAT(expect_error(f).what(), HasSubstr("startup.armed"));
  }
  // The crane's configuration never arms itself.
  std::ifstream in(testing::source_path("config/craned-hw.yaml"));
  const YAML::Node hw = YAML::Load(in);
  EXPECT_FALSE(hw["startup"].IsDefined())
      << "config/craned-hw.yaml must not have a startup section";
  const DaemonConfig sim = load_daemon_config(testing::source_path("config/craned.yaml"));
  EXPECT_TRUE(sim.startup_armed) << "the simulated demo arms itself";
}

TEST(DaemonConfig, MissingRequiredKeys) {
  const char* root_sections[] = {"crane_config", "controllers",   "drivers",
                                 "perception",   "loop",          "travel",
                                 "dds",          "safe_distance", "supervisor"};
  for (const char* s : root_sections) {
    ConfigFixture f;
    f.root().remove(s);
    EXPECT_THAT(expect_error(f).what(), HasSubstr(std::string(s) + ": required key is missing"))
        << s;
  }
  {
    ConfigFixture f;
    f.root()["loop"].remove("priority");
    EXPECT_THAT(expect_error(f).what(), HasSubstr("loop.priority: required key is missing"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"].remove("range_scanners");
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.range_scanners: required key is missing"));
  }
  {
    ConfigFixture f;
    f.root().remove("world");  // the sim drivers need it
    EXPECT_THAT(expect_error(f).what(), HasSubstr("world: required key is missing"));
  }
  {
    ConfigFixture f;
    f.root()["drivers"]["swing_sensor"].remove("type");
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("drivers.swing_sensor: needs type: <built-in driver> or plugin"));
  }
}

TEST(DaemonConfig, ControllerKindUnknown) {
  {
    ConfigFixture f;
    f.root()["controllers"]["braking"] = "magic";
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("controllers.braking: must be one of optimal, paper, ua, got 'magic'"));
  }
  {
    ConfigFixture f;
    f.root()["controllers"]["normal"] = "optimal";  // a braking controller only
    EXPECT_THAT(expect_error(f).what(),
                HasSubstr("controllers.normal: must be one of fast, mpc, ua, got 'optimal'"));
  }
}

TEST(DaemonConfig, BadDriverType) {
  ConfigFixture f;
  f.root()["drivers"]["range_scanners"][0]["type"] = "laser9000";
  const config::ConfigError e = expect_error(f, true);
  EXPECT_THAT(e.what(), HasSubstr("drivers.range_scanners[0].type: unknown range_scanner type "
                                  "'laser9000'"));
  EXPECT_EQ(e.key_path(), "drivers.range_scanners[0].type");
}

TEST(DaemonConfig, TypeAndPluginTogetherAreAmbiguous) {
  ConfigFixture f;
  f.root()["drivers"]["swing_sensor"]["plugin"] = "/usr/lib/x.so";
  EXPECT_THAT(expect_error(f).what(), HasSubstr("drivers.swing_sensor: give either type"));
}

TEST(DaemonConfig, MissingPluginFile) {
  ConfigFixture f;
  f.root()["drivers"]["swing_sensor"].remove("type");
  f.root()["drivers"]["swing_sensor"]["plugin"] = "plugins/libnothing.so";
  const config::ConfigError e = expect_error(f);
  EXPECT_THAT(e.what(), HasSubstr("drivers.swing_sensor.plugin: '"));
  EXPECT_THAT(e.what(), HasSubstr("plugins/libnothing.so': no such file"));
}

TEST(DaemonConfig, APluginThatIsNotASharedObjectIsRefused) {
  ConfigFixture f;
  const std::string fake = f.dir().file("fake.so");
  std::ofstream(fake) << "not an ELF file";
  f.root()["drivers"]["swing_sensor"].remove("type");
  f.root()["drivers"]["swing_sensor"]["plugin"] = fake;
  const config::ConfigError e = expect_error(f, true);
  EXPECT_EQ(e.key_path(), "drivers.swing_sensor.plugin");
  EXPECT_THAT(e.what(), HasSubstr(fake));
}

TEST(DaemonConfig, LearnedModelFingerprintMismatch) {
  ConfigFixture f;
  // A model learned with another rope length.
  DaemonConfig other = f.load();
  other.crane.rope_length_m = 2.0;
  safety::save_learned_model(testing::paper_model(other), f.dir().file("other-model.yaml"));
  f.root()["safe_distance"]["file"] = f.dir().file("other-model.yaml");
  const config::ConfigError e = expect_error(f, true);
  EXPECT_THAT(e.what(), HasSubstr("l=2"));    // the file's fingerprint ...
  EXPECT_THAT(e.what(), HasSubstr("l=1.6"));  // ... and the expected one
}

TEST(DaemonConfig, LearnedModelMissing) {
  ConfigFixture f;
  f.root()["safe_distance"]["file"] = f.dir().file("nowhere.yaml");
  EXPECT_THAT(expect_error(f, true).what(), HasSubstr("nowhere.yaml"));
}

TEST(DaemonConfig, DdsConfigFileMissing) {
  ConfigFixture f;
  f.root()["dds"]["config_file"] = "no-such-cyclonedds.xml";
  EXPECT_THAT(expect_error(f).what(), HasSubstr("dds.config_file"));
}

TEST(DaemonConfig, ErrorsPointAtTheOffendingLine) {
  ConfigFixture f;
  f.root()["loop"]["overrun_fault_count"] = 0;
  const std::string file = f.write();
  // Find the line of the key in the written text.
  std::ifstream in(file);
  std::string line;
  int number = 0, expected = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.find("overrun_fault_count") != std::string::npos) expected = number;
  }
  try {
    load_daemon_config(file);
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(e.line(), expected) << e.what();
    EXPECT_EQ(e.key_path(), "loop.overrun_fault_count");
    EXPECT_THAT(e.what(), HasSubstr(file + ":" + std::to_string(expected) + ":"));
  }
}

TEST(DaemonConfig, NotYaml) {
  testing::TempDir d;
  const std::string file = d.file("broken.yaml");
  std::ofstream(file) << "crane: [1, 2\n";
  EXPECT_THROW(load_daemon_config(file), config::ConfigError);
  EXPECT_THROW(load_daemon_config(d.file("absent.yaml")), config::ConfigError);
}

}  // namespace
}  // namespace craned::daemon
