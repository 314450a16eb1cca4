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
