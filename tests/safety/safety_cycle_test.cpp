// SafetyCycle: construction checks and the closed loop on the nonlinear plant
// with a synthetic model (the committed models are tested in scenario_test).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "craned/model/plant.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "test_models.hpp"

using namespace craned;
using namespace craned::safety;

namespace {
std::string write_model(const LearnedModel& m, const std::string& name) {
  const std::string file = std::string(CRANED_BINARY_DIR) + "/" + name;
  save_learned_model(m, file);
  return file;
}
}  // namespace

TEST(SafetyCycle, CreateRefusesAModelLearnedForAnotherCrane) {
  const auto setup = test::paper_crane();
  LearnedModel m = test::synthetic_model(setup, "mpc", "optimal");
  CraneParams other = setup.crane;
  other.payload_mass_kg = 8.0;
  m.fingerprints.crane = fingerprint(other);
  SafetySettings s = test::default_settings(PredictorKind::kVelocity);
  s.safe_distance.file = write_model(m, "safety_cycle_other.yaml");
  try {
    load_safety_cycle(setup.crane, setup.controllers, "mpc", "optimal", s);
    FAIL() << "accepted a model of another crane";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(fingerprint(other)), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fingerprint(setup.crane)), std::string::npos) << e.what();
  }
  // The same file for the crane it was learned for is accepted.
  m.fingerprints.crane = fingerprint(setup.crane);
  s.safe_distance.file = write_model(m, "safety_cycle_same.yaml");
  EXPECT_NO_THROW(load_safety_cycle(setup.crane, setup.controllers, "mpc", "optimal", s));
  // ... but not with another normal controller.
  EXPECT_THROW(load_safety_cycle(setup.crane, setup.controllers, "ua", "optimal", s),
               config::ConfigError);
}

TEST(SafetyCycle, StateModelNeedsAStateGrid) {
  const auto setup = test::paper_crane();
  LearnedModel m = test::synthetic_model(setup, "mpc", "optimal");
  m.state.reset();
  EXPECT_THROW(SafetyCycle(setup.crane, setup.controllers, "mpc", "optimal",
                           test::default_settings(PredictorKind::kState), m),
               config::ConfigError);
}

TEST(SafetyCycle, BrakesForAnObstacleAndHoldsBeforeIt) {
  const auto setup = test::paper_crane();
  SafetyCycle cycle(setup.crane, setup.controllers, "mpc", "optimal",
                    test::default_settings(PredictorKind::kState),
                    test::synthetic_model(setup, "mpc", "optimal"));
  const NonlinearPlant plant(setup.crane);
  State s = State::Zero();
  bool braked = false;
  double zone_at_decision = 0.0, d_at_decision = 0.0;
  CycleOutput out;
  for (int k = 0; k < 300; ++k) {
    const double t = k * setup.crane.period_s;
    CycleInput in;
    in.t_s = t;
    in.state = s;
    in.obstacles[0] = {true, 1.2 - s[kX], t, s[kX]};
    in.covered = {true, true};
    in.commands.go_to = k == 0;
    in.commands.target_m = 1.8;
    out = cycle.step(in);
    if (out.braking_started) {
      braked = true;
      zone_at_decision = out.zone_length_m;
      d_at_decision = out.obstacle_distance_m;
      EXPECT_EQ(out.mode, Mode::kBraking);
    }
    EXPECT_LE(std::abs(out.force_n), setup.crane.force_max_n);
    s = plant.step(s, out.force_n, setup.crane.period_s);
  }
  ASSERT_TRUE(braked);
  EXPECT_LE(d_at_decision, zone_at_decision);
  EXPECT_EQ(out.mode, Mode::kHolding);
  EXPECT_LT(s[kX] + setup.crane.rope_length_m * std::sin(s[kTheta]) + 0.09, 1.2);
  EXPECT_NEAR(out.obstacle_distance_m, 1.2 - s[kX], 1e-3);
  EXPECT_NEAR(out.obstacle_velocity_mps, 0.0, 1e-3);
}

// The travel limits reach the nominal controller: "fast" with a target
// beyond the +x limit (the daemon refuses such GOTOs; here the limit is the
// only thing that stops the trolley) holds the trolley at the limit, while
// the same cycle without limits passes it.
TEST(SafetyCycle, TravelLimitsHoldTheFastControllerInsideThem) {
  const auto setup = test::paper_crane();
  const double x_max = 0.4;
  const auto farthest_x = [&](bool limited) {
    SafetyCycle cycle(setup.crane, setup.controllers, "fast", "optimal",
                      test::default_settings(PredictorKind::kState),
                      test::synthetic_model(setup, "fast", "optimal"));
    if (limited) cycle.set_travel_limits(-10.0, x_max);
    const NonlinearPlant plant(setup.crane);
    State s = State::Zero();
    double farthest = 0.0;
    for (int k = 0; k < 200; ++k) {
      CycleInput in;
      in.t_s = k * setup.crane.period_s;
      in.state = s;
      in.covered = {true, true};
      in.commands.go_to = k == 0;
      in.commands.target_m = 2.0;
      const CycleOutput out = cycle.step(in);
      EXPECT_NE(out.mode, Mode::kFault);
      s = plant.step(s, out.force_n, setup.crane.period_s);
      farthest = std::max(farthest, s[kX]);
    }
    return farthest;
  };
  EXPECT_LE(farthest_x(true), x_max + 0.002);
  EXPECT_GT(farthest_x(false), x_max + 0.1);
}

TEST(SafetyCycle, BadTravelLimitsAreRefusedNamingBothValues) {
  const auto setup = test::paper_crane();
  SafetyCycle cycle(setup.crane, setup.controllers, "fast", "optimal",
                    test::default_settings(PredictorKind::kState),
                    test::synthetic_model(setup, "fast", "optimal"));
  for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{
           {1.0, 1.0}, {2.0, -1.0}, {std::nan(""), 1.0}, {0.0, INFINITY}}) {
    try {
      cycle.set_travel_limits(lo, hi);
      ADD_FAILURE() << "accepted x_min_m = " << lo << ", x_max_m = " << hi;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("x_min_m"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("x_max_m"), std::string::npos) << e.what();
    }
  }
  EXPECT_FALSE(std::isfinite(cycle.travel_limits().second));  // none taken
}
