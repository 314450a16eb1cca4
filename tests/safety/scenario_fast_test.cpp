// The paper's scenario with the fast positioning controller (issue 17,
// config/scenarios/paper-sim-fast.yaml): it reaches v_max sooner than the
// paper's MPC, so it meets the person faster; the learned model for fast
// (config/safe-distance-fast.yaml) and the danger zone must still stop it
// clear of the person with the swing within the limits.
#include <gtest/gtest.h>

#include <cmath>

#include "craned/safety/offline/scenario.hpp"
#include "test_models.hpp"

using namespace craned::safety;

TEST(ScenarioFast, PaperScenarioWithFastStopsClearOfThePerson) {
  const ScenarioResult r =
      run_scenario(load_scenario(test::source_path("config/scenarios/paper-sim-fast.yaml")));
  const ScenarioSummary& s = r.summary;
  ASSERT_TRUE(std::isfinite(s.brake_time_s)) << "never braked";
  EXPECT_FALSE(s.collision);
  EXPECT_GT(s.min_clearance_m, 0.0);
  EXPECT_LT(s.stop_position_m, 1.2);
  EXPECT_LT(r.trace.back().payload_front_m, 1.2);
  EXPECT_LE(s.max_swing_rad, 0.02);
  EXPECT_LE(s.max_swing_braking_rad, 0.02);
  ASSERT_TRUE(std::isfinite(s.stop_time_s)) << "never came to rest";
  EXPECT_EQ(s.final_mode, Mode::kHolding);
  EXPECT_EQ(s.unavoidable_events, 0);
}
