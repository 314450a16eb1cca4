// The nonlinear plant: conservation laws with no force, the small-swing
// frequency, and the response to a force.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "craned/model/plant.hpp"

using namespace craned;

namespace {

CraneParams paper_crane() {
  return CraneParams{};
}

TEST(NonlinearPlant, EnergyAndMomentumAreConservedWithoutForce) {
  const NonlinearPlant plant(paper_crane());
  // A large swing and a moving trolley: the nonlinear terms matter.
  State s = make_state(0.0, 0.25, 0.3, -0.2);
  const double e0 = plant.energy(s);
  const double p0 = plant.momentum(s);
  double worst_e = 0.0, worst_p = 0.0;
  for (int k = 0; k < 1200; ++k) {  // 60 s in control periods
    s = plant.step(s, 0.0, 0.05);
    worst_e = std::max(worst_e, std::abs(plant.energy(s) - e0) / std::abs(e0));
    worst_p = std::max(worst_p, std::abs(plant.momentum(s) - p0) / std::abs(p0));
  }
  EXPECT_LT(worst_e, 1e-6);
  EXPECT_LT(worst_p, 1e-6);
  // It really moved: the swing went through a full range of angles.
  EXPECT_GT(s[kX], 5.0);
}

TEST(NonlinearPlant, SmallSwingFrequencyMatchesTheLinearTheory) {
  const CraneParams p = paper_crane();
  const NonlinearPlant plant(p);
  State s = make_state(0.0, 0.0, 1e-4, 0.0);
  // Upward zero crossings of theta, located by linear interpolation.
  std::vector<double> crossings;
  const double h = 1e-3;
  double t = 0.0;
  for (int k = 0; k < 30000; ++k) {
    const State next = plant.step(s, 0.0, h);
    if (s[kTheta] < 0.0 && next[kTheta] >= 0.0) {
      crossings.push_back(t + h * (-s[kTheta]) / (next[kTheta] - s[kTheta]));
    }
    s = next;
    t += h;
  }
  ASSERT_GE(crossings.size(), 5u);
  const double period = (crossings.back() - crossings.front()) / (crossings.size() - 1);
  const double omega = 2.0 * std::numbers::pi / period;
  EXPECT_NEAR(omega, p.swing_frequency_radps(), 1e-4 * p.swing_frequency_radps());
}

TEST(NonlinearPlant, ForwardForceAcceleratesTrolleyAndSwingsPayloadBack) {
  const NonlinearPlant plant(paper_crane());
  const State s = plant.step(make_state(0, 0, 0, 0), 10.0, 0.2);
  EXPECT_GT(s[kV], 0.0);
  EXPECT_LT(s[kTheta], 0.0);  // accelerating forward: payload lags behind
  // Initially x_dd = F / M.
  const State d = plant.derivative(make_state(0, 0, 0, 0), 10.0);
  EXPECT_NEAR(d[kV], 10.0 / 20.0, 1e-12);
  EXPECT_NEAR(d[kThetaDot], -10.0 / (20.0 * 1.6), 1e-12);
}

TEST(NonlinearPlant, StepSplitsIntoSubstepsOfAtMostOneMillisecond) {
  const NonlinearPlant plant(paper_crane());
  const State s0 = make_state(0.0, 0.2, 0.01, 0.0);
  // One 50 ms call equals fifty 1 ms calls (same substeps).
  State a = plant.step(s0, 3.0, 0.05);
  State b = s0;
  for (int i = 0; i < 50; ++i) b = plant.step(b, 3.0, 0.001);
  EXPECT_LT((a - b).norm(), 1e-12);
  EXPECT_EQ(plant.step(s0, 3.0, 0.0), s0);
}

TEST(NonlinearPlant, PayloadPosition) {
  const NonlinearPlant plant(paper_crane());
  EXPECT_NEAR(plant.payload_position(make_state(1.0, 0, 0.02, 0)), 1.0 + 1.6 * std::sin(0.02),
              1e-15);
}

}  // namespace
