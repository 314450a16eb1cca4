// craned's loop in simulated time reproduces crane-scenario on the paper's
// scenario (config/scenarios/paper-sim.yaml: target 1.8 m, a person at 1.2 m).
//
// crane-scenario (safety::run_scenario) feeds SafetyCycle the plant's exact
// state and the exact obstacle distance. The daemon goes through its drivers:
// the encoder's theta (theta_dot from the observer), the drive's x and v, the
// lidar's scan through perception, on the world's 1 ms ticks. With the sensors
// noise-free (and a scan at every cycle) the two runs must agree: the same
// braking decision within one cycle, the stop within a few millimetres. With
// the default, seeded sensor noise of config/craned.yaml the run is
// reproducible and still close (looser bounds).
//
// Both runs use the same learned model (the paper's velocity fit, made by
// the test) and the same crane and controller sections.
#include <gtest/gtest.h>

#include <cmath>

#include "craned/daemon/run_summary.hpp"
#include "craned/safety/offline/scenario.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

struct Comparison {
  safety::ScenarioSummary scenario;
  safety::ScenarioSummary daemon;
  std::uint64_t refused_commands = 0;  ///< by the sim drive: of the other mode
};

Comparison run_both(bool ideal_sensors, const std::string& crane_file = "config/crane.yaml") {
  testing::LoopRig rig(
      [&](YAML::Node& root) {
        if (ideal_sensors) testing::make_ideal_sensors(root);
      },
      crane_file);
  const DaemonConfig& c = rig.config();

  safety::ScenarioSpec spec =
      safety::load_scenario(testing::source_path("config/scenarios/paper-sim.yaml"));
  spec.safety = c.safety;  // the velocity model of the fixture, same zone settings
  const safety::LearnedModel model = testing::paper_model(c);
  // The scenario's crane file and the daemon's copies of it must agree.
  // (Another crane file: the scenario runs with the daemon's crane.)
  const CraneParams scenario_crane = load_crane_params(spec.crane_config);
  if (crane_file == "config/crane.yaml") {
    EXPECT_EQ(fingerprint(scenario_crane), fingerprint(c.crane));
  }
  const safety::ScenarioResult expected = safety::run_scenario(spec, c.crane, c.controllers, model);

  const auto corridor = rig.system().detectors.front()->corridor(0.0, 1);
  SummaryAccumulator acc(c.crane, c.safety, &*c.world, corridor.half_width_m);
  const int cycles = static_cast<int>(std::lround(spec.duration_s / c.loop.period_s));
  for (int i = 0; i <= cycles; ++i) rig.step();
  for (const CycleRecord& r : rig.records()) acc.add(r);
  const auto* drive = dynamic_cast<const drivers::sim::SimDrive*>(rig.system().trolley_drive.get());
  EXPECT_NE(drive, nullptr);
  return {expected.summary, acc.summary(), drive != nullptr ? drive->rejected_commands() : 0};
}

TEST(SimVsScenario, NoiseFreeSensorsGiveTheSameBrakingAndStop) {
  const Comparison r = run_both(true);
  const double T = 0.05;
  ASSERT_FALSE(std::isnan(r.scenario.brake_time_s));
  ASSERT_FALSE(std::isnan(r.daemon.brake_time_s));
  EXPECT_NEAR(r.daemon.brake_time_s, r.scenario.brake_time_s, T + 1e-9);
  EXPECT_NEAR(r.daemon.brake_velocity_mps, r.scenario.brake_velocity_mps, 0.01);
  EXPECT_NEAR(r.daemon.stop_position_m, r.scenario.stop_position_m, 0.005);
  EXPECT_NEAR(r.daemon.zone_length_m, r.scenario.zone_length_m, 0.03);
  EXPECT_FALSE(r.daemon.collision);
  EXPECT_FALSE(r.scenario.collision);
  EXPECT_NEAR(r.daemon.min_clearance_m, r.scenario.min_clearance_m, 0.01);
  EXPECT_LT(r.daemon.max_swing_rad, 0.02);
  std::printf("scenario: %s\ndaemon:   %s\n", safety::summary_json(r.scenario).c_str(),
              safety::summary_json(r.daemon).c_str());
}

// The same with a speed-controlled drive (config/crane-velocity.yaml, CiA
// 402 CSV): the loop sends the controllers' speed setpoints by
// command_velocity to the simulated inverter, crane-scenario drives the same
// inverter model (DrivenPlant); they must agree as in force mode, and the
// drive must never have refused a command.
TEST(SimVsScenario, SpeedControlledDriveGivesTheSameBrakingAndStop) {
  const Comparison r = run_both(true, "config/crane-velocity.yaml");
  const double T = 0.05;
  ASSERT_FALSE(std::isnan(r.scenario.brake_time_s));
  ASSERT_FALSE(std::isnan(r.daemon.brake_time_s));
  EXPECT_NEAR(r.daemon.brake_time_s, r.scenario.brake_time_s, T + 1e-9);
  EXPECT_NEAR(r.daemon.brake_velocity_mps, r.scenario.brake_velocity_mps, 0.01);
  EXPECT_NEAR(r.daemon.stop_position_m, r.scenario.stop_position_m, 0.005);
  EXPECT_FALSE(r.daemon.collision);
  EXPECT_FALSE(r.scenario.collision);
  EXPECT_LT(r.scenario.stop_position_m, 1.2);
  EXPECT_LT(r.daemon.max_swing_rad, 0.0205);
  EXPECT_LT(r.scenario.max_swing_rad, 0.0205);
  EXPECT_EQ(r.refused_commands, 0u);
  std::printf("speed drive scenario: %s\nspeed drive daemon:   %s\n",
              safety::summary_json(r.scenario).c_str(), safety::summary_json(r.daemon).c_str());
}

TEST(SimVsScenario, TheDefaultSeededNoiseIsReproducibleAndStaysClose) {
  const Comparison a = run_both(false);
  const Comparison b = run_both(false);
  EXPECT_EQ(a.daemon.brake_time_s, b.daemon.brake_time_s) << "seeded noise: same run twice";
  EXPECT_EQ(a.daemon.stop_position_m, b.daemon.stop_position_m);
  EXPECT_NEAR(a.daemon.brake_time_s, a.scenario.brake_time_s, 2 * 0.05 + 1e-9);
  EXPECT_NEAR(a.daemon.stop_position_m, a.scenario.stop_position_m, 0.02);
  EXPECT_FALSE(a.daemon.collision);
  std::printf("scenario: %s\ndaemon:   %s\n", safety::summary_json(a.scenario).c_str(),
              safety::summary_json(a.daemon).c_str());
}

}  // namespace
}  // namespace craned::daemon
