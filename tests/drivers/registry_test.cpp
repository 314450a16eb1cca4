// DriverRegistry: the built-in table, and plugins loaded with dlopen.
#include "craned/drivers/registry.hpp"

#include <dlfcn.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "craned/drivers/builtin.hpp"
#include "craned/drivers/plugin.hpp"
#include "craned/drivers/sim/drive.hpp"
#include "sim_helpers.hpp"

namespace craned::drivers {
namespace {

using test::make_world;
using test::yaml;

// The message of the DriverLoadError that `fn` throws ("" if none).
template <typename Fn>
std::string load_error(Fn fn) {
  try {
    fn();
  } catch (const DriverLoadError& e) {
    return e.what();
  }
  return "";
}

bool is_loaded(const char* path) {
  void* h = dlopen(path, RTLD_NOW | RTLD_NOLOAD);
  if (h == nullptr) return false;
  dlclose(h);  // RTLD_NOLOAD took a reference too
  return true;
}

TEST(DriveStateText, EveryStateHasItsOwnName) {
  std::set<std::string> names;
  for (auto s : {DriveState::kDisabled, DriveState::kEnabling, DriveState::kEnabled,
                 DriveState::kQuickStop, DriveState::kFault}) {
    names.insert(to_string(s));
  }
  EXPECT_EQ(names.size(), 5u);
  EXPECT_EQ(names.count("unknown"), 0u);
  EXPECT_STREQ(to_string(DriveState::kQuickStop), "quick_stop");
}

TEST(DriverKindText, RoundTripsAndRejectsOthers) {
  for (auto k : {DriverKind::kSwingSensor, DriverKind::kRangeScanner, DriverKind::kTrolleyDrive}) {
    ASSERT_TRUE(parse_driver_kind(to_string(k)).has_value());
    EXPECT_EQ(*parse_driver_kind(to_string(k)), k);
  }
  EXPECT_FALSE(parse_driver_kind("encoder").has_value());
  EXPECT_STREQ(to_string(DriverKind::kRangeScanner), "range_scanner");
}

TEST(DriverRegistry, UnknownTypeNamesTheTypeAndTheKnownOnes) {
  DriverRegistry reg;
  reg.add_trolley_drive("alpha", [] { return std::unique_ptr<TrolleyDrive>(); });
  const std::string msg = load_error([&] { reg.make_trolley_drive("beta"); });
  EXPECT_NE(msg.find("trolley_drive"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'beta'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("alpha"), std::string::npos) << msg;
  // A type of another kind is not found either.
  EXPECT_FALSE(reg.has(DriverKind::kSwingSensor, "alpha"));
  EXPECT_NE(load_error([&] { reg.make_swing_sensor("alpha"); }), "");
}

TEST(DriverRegistry, RejectsTheSameTypeTwiceAndFactoriesThatMakeNothing) {
  DriverRegistry reg;
  reg.add_swing_sensor("x", [] { return std::unique_ptr<SwingAngleSensor>(); });
  EXPECT_THROW(reg.add_swing_sensor("x", [] { return std::unique_ptr<SwingAngleSensor>(); }),
               std::invalid_argument);
  EXPECT_THROW(reg.add_swing_sensor("", [] { return std::unique_ptr<SwingAngleSensor>(); }),
               std::invalid_argument);
  const std::string msg = load_error([&] { reg.make_swing_sensor("x"); });
  EXPECT_NE(msg.find("made nothing"), std::string::npos) << msg;
}

TEST(BuiltinDrivers, SimDriversShareTheWorld) {
  auto world = make_world("{}");
  DriverRegistry reg;
  register_builtin_drivers(reg, world, 0.05);
  for (auto k : {DriverKind::kSwingSensor, DriverKind::kRangeScanner, DriverKind::kTrolleyDrive}) {
    EXPECT_TRUE(reg.has(k, "sim")) << to_string(k);
  }
  EXPECT_EQ(reg.has(DriverKind::kTrolleyDrive, "canopen_cia402"), have_canopen_drivers());
  EXPECT_EQ(reg.has(DriverKind::kSwingSensor, "canopen_cia406"), have_canopen_drivers());
  EXPECT_EQ(reg.has(DriverKind::kRangeScanner, "sick_cola"), have_sick_drivers());

  auto drive = reg.make_trolley_drive("sim");
  ASSERT_NE(dynamic_cast<sim::SimDrive*>(drive.get()), nullptr);
  const auto r = test::parameters("{}");
  drive->configure(r);
  ASSERT_TRUE(drive->activate(0).ok);
  for (TimeNs t = 0; t < kNsPerSecond; t += 50 * test::kMs)
    drive->command_force(t, 5.0);  // one a cycle
  drive->read(kNsPerSecond);
  // The drive pushed the world the registry was given.
  EXPECT_GT(world->state()[kV], 0.1);
  EXPECT_NE(reg.make_swing_sensor("sim"), nullptr);
  EXPECT_NE(reg.make_range_scanner("sim"), nullptr);
}

TEST(BuiltinDrivers, SimWithoutAWorldSaysWhatIsMissing) {
  DriverRegistry reg;
  register_builtin_drivers(reg, nullptr, 0.05);
  const std::string msg = load_error([&] { reg.make_swing_sensor("sim"); });
  EXPECT_NE(msg.find("world"), std::string::npos) << msg;
}

TEST(DriverPlugin, LoadsConfiguresAndReadsTheFakeSensor) {
  auto sensor = DriverRegistry::load_swing_sensor(CRANED_TEST_PLUGIN_FAKE_SWING);
  ASSERT_NE(sensor, nullptr);
  const auto r = test::parameters("theta_rad: 0.0125");
  sensor->configure(r);
  ASSERT_TRUE(sensor->activate(0).ok);
  const SwingSample s = sensor->read(7 * test::kMs);
  EXPECT_TRUE(s.header.valid);
  EXPECT_EQ(s.header.stamp_ns, 7 * test::kMs);
  EXPECT_DOUBLE_EQ(s.theta_rad, 0.0125);
  // The plugin's strict reading works across the boundary.
  const auto bad = test::parameters("theta_rad: 0.0125\nextra: 1");
  EXPECT_THROW(sensor->configure(bad), config::ConfigError);
}

TEST(DriverPlugin, StaysLoadedWhileADriverFromItLives) {
  const char* path = CRANED_TEST_PLUGIN_FAKE_SWING;
  std::weak_ptr<void> library;
  {
    auto first = DriverRegistry::load_swing_sensor(path);
    auto second = DriverRegistry::load_swing_sensor(path);
    library = first.get_deleter().library;
    EXPECT_FALSE(library.expired());
    EXPECT_EQ(library.use_count(), 1);  // each driver holds its own dlopen reference
    first.reset();
    EXPECT_TRUE(library.expired());  // dlclose'd with the driver it served...
    EXPECT_TRUE(is_loaded(path));    // ...but the second driver still holds the object
    const auto r = test::parameters("theta_rad: 0.5");
    second->configure(r);
    EXPECT_DOUBLE_EQ(second->read(0).theta_rad, 0.5);  // its code is still there
    library = second.get_deleter().library;
  }
  EXPECT_TRUE(library.expired());  // the last driver is gone: its reference was released
  // (glibc may still keep this object mapped: it holds STB_GNU_UNIQUE symbols
  // from libstdc++ templates, which make a shared object non-unloadable.)
}

TEST(DriverPlugin, RejectsAnotherAbiVersionNamingPathAndVersions) {
  const std::string msg =
      load_error([] { DriverRegistry::load_swing_sensor(CRANED_TEST_PLUGIN_BAD_ABI); });
  EXPECT_NE(msg.find(CRANED_TEST_PLUGIN_BAD_ABI), std::string::npos) << msg;
  EXPECT_NE(msg.find("ABI version " + std::to_string(kDriverAbiVersion + 998)), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("expects " + std::to_string(kDriverAbiVersion)), std::string::npos) << msg;
  EXPECT_FALSE(is_loaded(CRANED_TEST_PLUGIN_BAD_ABI));
}

TEST(DriverPlugin, RefusesAPluginBuiltForTheOldAbiNamingBothVersionsAndThePath) {
  // Version 1 passed a config::MapReader (a yaml-cpp node) to configure().
  const std::string msg =
      load_error([] { DriverRegistry::load_swing_sensor(CRANED_TEST_PLUGIN_OLD_ABI); });
  EXPECT_NE(msg.find(std::string("driver plugin '") + CRANED_TEST_PLUGIN_OLD_ABI + "'"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("ABI version 1,"), std::string::npos) << msg;
  EXPECT_NE(msg.find("craned expects 2"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rebuild the plugin"), std::string::npos) << msg;
  EXPECT_FALSE(is_loaded(CRANED_TEST_PLUGIN_OLD_ABI));
}

TEST(DriverPlugin, ParametersCrossTheBoundaryAsTextAndKeepFileLineAndKey) {
  // What the daemon hands a driver: the configuration's text and the keys to
  // the driver's mapping. The plugin's own strict reader names file:line:key.
  auto sensor = DriverRegistry::load_swing_sensor(CRANED_TEST_PLUGIN_FAKE_SWING);
  DriverParameters p;
  p.document =
      "drivers:\n"
      "  swing_sensor:\n"
      "    plugin: ./fake.so\n"
      "    parameters:\n"
      "      theta_rad: 0.25\n"
      "      gain: 3\n";
  p.keys = {"drivers", "swing_sensor", "parameters"};
  p.source = "craned-plugin.yaml";
  EXPECT_EQ(p.key_path(), "drivers.swing_sensor.parameters");
  try {
    sensor->configure(p);
    FAIL() << "an unknown key was accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "craned-plugin.yaml:6: drivers.swing_sensor.parameters.gain: unknown key");
    EXPECT_EQ(e.line(), 6);
  }
  p.document.erase(p.document.find("      gain: 3\n"));
  sensor->configure(p);
  ASSERT_TRUE(sensor->activate(0).ok);
  EXPECT_DOUBLE_EQ(sensor->read(0).theta_rad, 0.25);
  // No parameters at all: an empty mapping, and a missing key is named with its path.
  DriverParameters none;
  none.keys = p.keys;
  none.source = p.source;
  try {
    sensor->configure(none);
    FAIL() << "a missing key was accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("drivers.swing_sensor.parameters.theta_rad: required key "
                                         "is missing"),
              std::string::npos)
        << e.what();
  }
}

TEST(DriverPlugin, RejectsAMissingSymbolNamingIt) {
  const std::string msg =
      load_error([] { DriverRegistry::load_swing_sensor(CRANED_TEST_PLUGIN_NO_CREATE); });
  EXPECT_NE(msg.find(CRANED_TEST_PLUGIN_NO_CREATE), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing symbol craned_driver_create"), std::string::npos) << msg;
}

TEST(DriverPlugin, RejectsAMissingFileNamingIt) {
  const std::string path = std::string(CRANED_TEST_PLUGIN_FAKE_SWING) + ".missing";
  const std::string msg = load_error([&] { DriverRegistry::load_trolley_drive(path); });
  EXPECT_NE(msg.find("'" + path + "'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot load"), std::string::npos) << msg;
}

TEST(DriverPlugin, RejectsAKindThePluginDoesNotHave) {
  const std::string msg =
      load_error([] { DriverRegistry::load_trolley_drive(CRANED_TEST_PLUGIN_FAKE_SWING); });
  EXPECT_NE(msg.find("has no trolley_drive"), std::string::npos) << msg;
}

TEST(DriverPlugin, RejectsADriverOfTheWrongKind) {
  // The fake answers "range_scanner" with a swing sensor.
  const std::string msg =
      load_error([] { DriverRegistry::load_range_scanner(CRANED_TEST_PLUGIN_FAKE_SWING); });
  EXPECT_NE(msg.find("another kind"), std::string::npos) << msg;
}

}  // namespace
}  // namespace craned::drivers
