// Nominal (positioning) controllers on the nonlinear plant: from rest to a
// target, arriving, settling, within the swing, speed and force limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>

#include "craned/controllers/positioning_mpc.hpp"
#include "craned/model/plant.hpp"
#include "test_support.hpp"

namespace craned {
namespace {

struct MoveResult {
  State final_state = State::Zero();
  double max_swing_rad = 0.0;
  double max_speed_mps = 0.0;
  double max_force_n = 0.0;
  double arrival_s = -1.0;  // first step reporting at_rest
  double max_swing_after_arrival_rad = 0.0;
  int failed_steps = 0;
};

MoveResult move(NominalController& c, const CraneParams& crane, double target_m,
                double duration_s) {
  const NonlinearPlant plant(crane);
  State s = State::Zero();
  c.set_target(target_m);
  c.start(s, 0.0);
  MoveResult r;
  const int periods = static_cast<int>(duration_s / crane.period_s);
  for (int k = 0; k < periods; ++k) {
    const double t = k * crane.period_s;
    const double f = c.step(s, t);
    if (!c.last_step().ok) ++r.failed_steps;
    if (c.last_step().at_rest && r.arrival_s < 0.0) r.arrival_s = t;
    r.max_force_n = std::max(r.max_force_n, std::abs(f));
    for (int i = 0; i < 50; ++i) {
      s = plant.step(s, f, crane.period_s / 50);
      r.max_swing_rad = std::max(r.max_swing_rad, std::abs(s[kTheta]));
      r.max_speed_mps = std::max(r.max_speed_mps, std::abs(s[kV]));
      if (r.arrival_s >= 0.0) {
        r.max_swing_after_arrival_rad =
            std::max(r.max_swing_after_arrival_rad, std::abs(s[kTheta]));
      }
    }
  }
  r.final_state = s;
  return r;
}

class Positioning : public ::testing::TestWithParam<const char*> {};

TEST_P(Positioning, ReachesTheTargetAndSettles) {
  const auto& s = test::setup();
  auto c = make_nominal_controller(GetParam(), s.crane, *s.controllers);
  EXPECT_STREQ(c->name(), GetParam());
  const MoveResult r = move(*c, s.crane, 1.8, 16.0);
  EXPECT_NEAR(r.final_state[kX], 1.8, 0.005);
  EXPECT_LT(std::abs(r.final_state[kV]), 0.001);
  EXPECT_LE(r.max_swing_rad, 0.0205);
  EXPECT_LE(r.max_speed_mps, s.crane.v_max_mps * 1.01);
  EXPECT_LE(r.max_force_n, s.crane.force_max_n + 1e-9);
  EXPECT_GT(r.arrival_s, 0.0);
  EXPECT_LT(r.arrival_s, 13.0);
  EXPECT_LE(r.max_swing_after_arrival_rad, 0.002);
  EXPECT_EQ(r.failed_steps, 0);
  EXPECT_TRUE(c->last_step().at_rest);
}

TEST_P(Positioning, MovesBackwardsAndShortDistancesToo) {
  const auto& s = test::setup();
  auto c = make_nominal_controller(GetParam(), s.crane, *s.controllers);
  const MoveResult r = move(*c, s.crane, -0.3, 14.0);
  EXPECT_NEAR(r.final_state[kX], -0.3, 0.005);
  EXPECT_LE(r.max_swing_rad, 0.0205);
  EXPECT_DOUBLE_EQ(c->target(), -0.3);
}

INSTANTIATE_TEST_SUITE_P(Controllers, Positioning, ::testing::Values("mpc", "ua"));

// The positioning MPC keeps |v| <= v_max and |theta| <= theta_max on the
// nonlinear plant whatever the distance to the target. (Before its reference
// was rate-limited to v_max, the tracking cost grew with the distance and
// beat the exact penalties: 0.64 m/s and 0.070 rad within 30 s towards 20 m,
// 12 m/s and 0.082 rad towards 1000 m.)
constexpr double kSpeedTolerance_mps = 1e-3;
constexpr double kSwingBound_rad = 0.0205;

struct TargetCase {
  double target_m;
  double duration_s;
  bool arrives;  ///< within duration_s
};

void PrintTo(const TargetCase& c, std::ostream* os) {
  *os << "target=" << c.target_m << "m for " << c.duration_s << "s";
}

class PositioningMpcTarget : public ::testing::TestWithParam<TargetCase> {};

TEST_P(PositioningMpcTarget, KeepsTheSpeedAndSwingLimitsAtAnyDistance) {
  const TargetCase c = GetParam();
  const auto& s = test::setup();
  PositioningMpc mpc(s.crane, s.controllers->positioning_mpc);
  const MoveResult r = move(mpc, s.crane, c.target_m, c.duration_s);
  EXPECT_LE(r.max_speed_mps, s.crane.v_max_mps + kSpeedTolerance_mps);
  EXPECT_LE(r.max_swing_rad, kSwingBound_rad);
  EXPECT_LE(r.max_force_n, s.crane.force_max_n + 1e-9);
  EXPECT_EQ(r.failed_steps, 0);
  const double direction = c.target_m > 0.0 ? 1.0 : -1.0;
  if (c.arrives) {
    EXPECT_NEAR(r.final_state[kX], c.target_m, 0.005);
    EXPECT_LT(std::abs(r.final_state[kV]), 0.001);
    EXPECT_GT(r.arrival_s, 0.0);
    EXPECT_LE(r.max_swing_after_arrival_rad, 0.002);
    EXPECT_TRUE(mpc.last_step().at_rest);
  } else {
    // Still on its way, cruising at the speed limit: not stalled, not past
    // the target. (30 s from rest at v_max: at most 9 m.)
    EXPECT_GT(direction * r.final_state[kV], 0.95 * s.crane.v_max_mps);
    EXPECT_GT(direction * r.final_state[kX], 0.8 * s.crane.v_max_mps * c.duration_s);
    EXPECT_LT(direction * r.final_state[kX], std::abs(c.target_m));
    EXPECT_LT(r.arrival_s, 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Distances, PositioningMpcTarget,
                         ::testing::Values(TargetCase{0.5, 16.0, true}, TargetCase{1.8, 16.0, true},
                                           TargetCase{20.0, 30.0, false},
                                           TargetCase{1000.0, 30.0, false},
                                           TargetCase{-20.0, 30.0, false},
                                           TargetCase{-1000.0, 30.0, false}));

TEST(PositioningMpc, QpSize) {
  const auto& s = test::setup();
  PositioningMpc mpc(s.crane, s.controllers->positioning_mpc);
  EXPECT_EQ(mpc.qp_variables(), s.controllers->positioning_mpc.control_moves + 2);
  EXPECT_EQ(mpc.qp_constraints(), 4 * s.controllers->positioning_mpc.horizon_steps);
}

}  // namespace
}  // namespace craned
