// The paper's scenarios closed-loop on the nonlinear plant with SafetyCycle
// and the committed learned models (config/scenarios, config/safe-distance*.yaml).
#include "craned/safety/offline/scenario.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_models.hpp"

using namespace craned::safety;

namespace {
ScenarioResult run(const std::string& name) {
  return run_scenario(load_scenario(test::source_path("config/scenarios/" + name)));
}
}  // namespace

TEST(Scenario, PaperSimulationStopsBeforeThePersonWithoutSwing) {
  const ScenarioResult r = run("paper-sim.yaml");
  const ScenarioSummary& s = r.summary;
  ASSERT_TRUE(std::isfinite(s.brake_time_s)) << "never braked";
  EXPECT_GT(s.brake_velocity_mps, 0.1);
  EXPECT_GT(s.zone_length_m, 0.18);
  EXPECT_FALSE(s.collision);
  EXPECT_GT(s.min_clearance_m, 0.0);
  // Stops before the person at 1.2 m: the payload's (expanded) front edge too.
  EXPECT_LT(s.stop_position_m, 1.2);
  EXPECT_LT(r.trace.back().payload_front_m, 1.2);
  EXPECT_LE(s.max_swing_rad, 0.0205);
  EXPECT_LE(s.max_swing_braking_rad, 0.0205);
  ASSERT_TRUE(std::isfinite(s.stop_time_s)) << "never came to rest";
  EXPECT_EQ(s.final_mode, Mode::kHolding);
  EXPECT_EQ(s.unavoidable_events, 0);
}

TEST(Scenario, SuddenObstacleInsideTheZoneIsUnavoidableButStillBrakes) {
  const ScenarioResult r = run("sudden-obstacle.yaml");
  const ScenarioSummary& s = r.summary;
  ASSERT_TRUE(std::isfinite(s.brake_time_s));
  EXPECT_GE(s.unavoidable_events, 1);
  EXPECT_GT(s.impact_speed_mps, 0.0);
  EXPECT_TRUE(std::isfinite(s.stop_time_s));
  EXPECT_LE(s.max_swing_braking_rad, 0.0205);
}

TEST(Scenario, WalkingPersonIsAvoided) {
  const ScenarioSummary s = run("walking-obstacle.yaml").summary;
  ASSERT_TRUE(std::isfinite(s.brake_time_s));
  EXPECT_FALSE(s.collision);
  EXPECT_LE(s.max_swing_rad, 0.0205);
}

// The ideal sensor covers -x too: the paper's scenario mirrored (target
// -1.8 m, the person's face at -1.2 m) brakes as the original does, and its
// stop mirrors the original's (the side frames are mirror images).
TEST(Scenario, ThePaperSimulationMirroredTowardsMinusXStopsAsTheOriginal) {
  const ScenarioSpec spec = load_scenario(test::source_path("config/scenarios/paper-sim.yaml"));
  ScenarioSpec mirrored = spec;
  mirrored.target_m = -spec.target_m;
  ASSERT_EQ(mirrored.world.obstacles.size(), 1u);
  mirrored.world.obstacles[0].x_m = -spec.world.obstacles[0].x_m;
  const ScenarioSummary a = run_scenario(spec).summary;
  const ScenarioSummary b = run_scenario(mirrored).summary;
  ASSERT_TRUE(std::isfinite(b.brake_time_s)) << "never braked towards -x";
  EXPECT_FALSE(b.collision);
  EXPECT_GT(b.min_clearance_m, 0.0);
  EXPECT_GT(b.stop_position_m, -1.2);
  EXPECT_EQ(b.final_mode, Mode::kHolding);
  EXPECT_NEAR(b.brake_time_s, a.brake_time_s, 1e-9);
  EXPECT_NEAR(b.stop_position_m, -a.stop_position_m, 1e-6);
  EXPECT_NEAR(b.min_clearance_m, a.min_clearance_m, 1e-6);
}

// Without obstacles a move towards -x is made (before, the -x corridor was
// not covered and the GOTO refused).
TEST(Scenario, AMoveTowardsMinusXWithoutObstaclesArrives) {
  ScenarioSpec spec = load_scenario(test::source_path("config/scenarios/paper-sim.yaml"));
  spec.world.obstacles.clear();
  spec.target_m = -1.8;
  spec.duration_s = 20.0;
  const ScenarioResult r = run_scenario(spec);
  EXPECT_FALSE(std::isfinite(r.summary.brake_time_s));
  EXPECT_NEAR(r.trace.back().state[craned::kX], -1.8, 0.005);
}
