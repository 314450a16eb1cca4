// SafetyCycle::step allocates nothing, over a run through every mode
// (moving, braking for an obstacle, holding, resuming, stop, e-stop, reset,
// fault) with both predictors, on the nonlinear plant.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "craned/model/plant.hpp"
#include "test_models.hpp"

using namespace craned;
using namespace craned::safety;

namespace {

void run_through_every_mode(PredictorKind kind) {
  const auto setup = test::paper_crane();
  SafetyCycle cycle(setup.crane, setup.controllers, "mpc", "optimal", test::default_settings(kind),
                    test::synthetic_model(setup, "mpc", "optimal"));
  const NonlinearPlant plant(setup.crane);
  State s = State::Zero();
  std::size_t allocations = 0;
  int modes_seen = 0;
  for (int k = 0; k < 1200; ++k) {
    const double t = k * setup.crane.period_s;
    CycleInput in;
    in.t_s = t;
    in.state = s;
    // An obstacle at 1.2 m for the first 20 s, then gone; a spurious echo at k = 100.
    if (t < 20.0) in.obstacles[0] = {true, (k == 100 ? 0.3 : 1.2) - s[kX], t, s[kX]};
    in.covered = {true, true};
    in.commands.go_to = k == 0 || k == 700;
    in.commands.target_m = k == 0 ? 1.8 : 0.5;
    in.commands.stop = k == 750;
    in.commands.estop = k == 900;
    in.commands.reset = k == 1000;
    in.fault = k >= 1100;
    CycleOutput out;
    {
      craned::testing::AllocationScope scope;
      out = cycle.step(in);
      allocations += scope.count();
    }
    modes_seen |= 1 << static_cast<int>(out.mode);
    s = plant.step(s, out.force_n, setup.crane.period_s);
  }
  EXPECT_EQ(allocations, 0u);
  // The run really went through every mode.
  for (Mode m :
       {Mode::kIdle, Mode::kMoving, Mode::kBraking, Mode::kHolding, Mode::kFault, Mode::kEstop}) {
    EXPECT_TRUE(modes_seen & (1 << static_cast<int>(m))) << to_string(m);
  }
}

}  // namespace

TEST(SafetyCycleAllocation, VelocityPredictorStepAllocatesNothing) {
  run_through_every_mode(PredictorKind::kVelocity);
}

TEST(SafetyCycleAllocation, StatePredictorStepAllocatesNothing) {
  run_through_every_mode(PredictorKind::kState);
}
