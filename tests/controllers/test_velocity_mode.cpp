// Velocity mode (crane.drive.mode: velocity, a speed-controlled inverter,
// CiA 402 CSV): every controller commands the drive's speed setpoint, judged
// on the nonlinear plant with the drive's speed loop (DrivenPlant: lag,
// acceleration, jerk and torque limits). BrakingMpc against the physical
// limit of braking in this mode (the acceleration bound instead of the force
// bound), with and without speed_bound initial; the paper's MPC and UA
// braking; the positioning controllers; and a set of other cranes
// (tests/data/cranes) in both drive modes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <ostream>
#include <sstream>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/braking_limit.hpp"
#include "craned/controllers/braking_mpc.hpp"
#include "craned/controllers/braking_sim.hpp"
#include "craned/controllers/factory.hpp"
#include "craned/model/plant.hpp"

namespace craned {
namespace {

struct Crane {
  CraneParams crane;
  std::shared_ptr<const ControllersConfig> controllers;
};

Crane load(const std::string& relative, DriveParams::Mode mode) {
  auto root = config::MapReader::from_file(std::string(CRANED_SOURCE_DIR) + "/" + relative);
  auto section = root.map("crane");
  Crane c;
  c.crane = read_crane_params(section);
  set_drive_mode(c.crane, mode);
  c.controllers = read_controllers_config(root, c.crane);
  return c;
}

const Crane& speed_lab_crane() {
  static const Crane c = load("config/crane-velocity.yaml", DriveParams::Mode::kVelocity);
  return c;
}

constexpr double kSwingBound_rad = 0.0205;  // theta_max 0.02 + the sampling between periods
constexpr double kResidualBound_rad = 0.002;

double limit_of(const CraneParams& crane, const State& s0,
                BrakingLimitOptions::SpeedBound bound = BrakingLimitOptions::SpeedBound::kNone) {
  BrakingLimitOptions o;
  o.tolerance_m = 1e-5;
  o.speed_bound = bound;
  const BrakingLimit limit = compute_braking_limit(crane, s0, o);
  EXPECT_TRUE(limit.ok);
  return limit.payload_reach_m;
}

void expect_speed_mode_stop(const BrakingResult& r, const CraneParams& crane,
                            const std::string& what) {
  EXPECT_TRUE(r.stopped) << what;
  EXPECT_LE(r.max_swing_rad, crane.theta_max_rad * 1.025) << what;
  EXPECT_LE(r.residual_swing_rad, kResidualBound_rad) << what;
  // The drive's ramp is never exceeded (its limit, the jerk's rounding).
  EXPECT_LE(r.max_accel_mps2, crane.drive.accel_limit_mps2 * (1.0 + 1e-9)) << what;
  EXPECT_LE(r.max_force_n, crane.force_max_n + 1e-9) << what;
}

struct Start {
  double v0, theta0, thetadot0;
};
std::ostream& operator<<(std::ostream& os, const Start& s) {
  return os << "v0=" << s.v0 << " theta0=" << s.theta0 << " thetadot0=" << s.thetadot0;
}

class OptimalSpeedMode : public ::testing::TestWithParam<Start> {};

TEST_P(OptimalSpeedMode, StopsWithinTwoPercentOfTheAccelerationBoundLimit) {
  const Crane& c = speed_lab_crane();
  const Start st = GetParam();
  const State s0 = make_state(0.0, st.v0, st.theta0, st.thetadot0);
  auto mpc = make_braking_controller("optimal", c.crane, *c.controllers);
  ASSERT_EQ(mpc->command_kind(), CommandKind::kVelocity);
  const BrakingResult r = simulate_braking(c.crane, *mpc, s0, {});
  expect_speed_mode_stop(r, c.crane, "optimal");
  EXPECT_EQ(r.failed_steps, 0);
  EXPECT_LE(r.max_speed_mps, std::max(c.crane.v_max_mps, std::abs(st.v0)) + 1e-3);
  const double limit = limit_of(c.crane, s0);
  EXPECT_LE(r.payload_reach_m, 1.02 * limit) << "limit " << limit;
  EXPECT_GE(r.payload_reach_m, limit - 1e-4);  // a limit that is one
}

// The envelope of the paper's crane (|swing| <= 0.75 theta_max), both signs.
INSTANTIATE_TEST_SUITE_P(Envelope, OptimalSpeedMode,
                         ::testing::Values(Start{0.05, 0, 0}, Start{0.1, 0, 0}, Start{0.2, 0, 0},
                                           Start{0.3, 0, 0}, Start{0.2, 0.01, 0},
                                           Start{0.25, -0.01, 0}, Start{0.1, 0, 0.02},
                                           Start{-0.15, 0.005, -0.02}));

TEST(OptimalSpeedMode, SpeedBoundInitialNeverSpeedsUpAndKeepsItsMonitoredRamp) {
  const Crane& c = speed_lab_crane();
  BrakingMpcConfig cfg = c.controllers->braking_mpc;
  cfg.speed_bound = BrakingMpcConfig::SpeedBound::kInitial;
  BrakingMpc mpc(c.crane, cfg);
  for (const Start st : {Start{0.05, 0, 0}, Start{0.1, 0.01, 0}, Start{0.2, -0.01, 0.02}}) {
    const State s0 = make_state(0.0, st.v0, st.theta0, st.thetadot0);
    const BrakingResult r = simulate_braking(c.crane, mpc, s0, {});
    std::ostringstream what;
    what << st;
    expect_speed_mode_stop(r, c.crane, what.str());
    // SS1 / SBR: |v| never above the speed at the decision ...
    EXPECT_LE(r.max_speed_mps, std::abs(st.v0) + 1e-3) << what.str();
    // ... and never above the ramp published with the decision.
    EXPECT_TRUE(r.ramp.valid) << what.str();
    EXPECT_LE(r.ramp_excess_mps, 0.0) << what.str();
    const double limit = limit_of(c.crane, s0, BrakingLimitOptions::SpeedBound::kInitial);
    EXPECT_LE(r.payload_reach_m, 1.03 * limit) << what.str() << " limit " << limit;
  }
}

TEST(OtherSpeedModeBraking, PaperAndUaStopWithinTheSwingBound) {
  const Crane& c = speed_lab_crane();
  for (const char* kind : {"paper", "ua"}) {
    for (double v0 : {0.1, 0.3}) {
      auto braking = make_braking_controller(kind, c.crane, *c.controllers);
      ASSERT_EQ(braking->command_kind(), CommandKind::kVelocity) << kind;
      const BrakingResult r = simulate_braking(c.crane, *braking, make_state(0, v0, 0, 0), {});
      expect_speed_mode_stop(r, c.crane, std::string(kind) + " v0=" + std::to_string(v0));
      EXPECT_LE(r.max_speed_mps, v0 + 1e-3) << kind;
    }
  }
}

TEST(SpeedModePositioning, EveryNominalControllerArrivesWithinTheLimits) {
  const Crane& c = speed_lab_crane();
  const CraneParams& p = c.crane;
  for (const char* kind : {"fast", "mpc", "ua"}) {
    for (double target : {1.0, -0.4}) {
      auto nominal = make_nominal_controller(kind, p, *c.controllers);
      ASSERT_EQ(nominal->command_kind(), CommandKind::kVelocity) << kind;
      DrivenPlant plant(p);
      nominal->set_target(target);
      nominal->start(plant.state(), 0.0);
      double max_swing = 0.0, max_speed = 0.0, max_accel = 0.0, arrival = -1.0;
      for (int k = 0; k < 600; ++k) {  // 30 s
        const double u = nominal->step(plant.state(), k * p.period_s);
        if (nominal->last_step().at_rest && arrival < 0.0) arrival = k * p.period_s;
        for (int i = 0; i < 50; ++i) {
          plant.advance(u, p.period_s / 50);
          max_swing = std::max(max_swing, std::abs(plant.state()[kTheta]));
          max_speed = std::max(max_speed, std::abs(plant.state()[kV]));
          max_accel = std::max(max_accel, std::abs(plant.acceleration_mps2()));
        }
      }
      const std::string what = std::string(kind) + " to " + std::to_string(target);
      EXPECT_GE(arrival, 0.0) << what;
      EXPECT_NEAR(plant.state()[kX], target, 0.006) << what;
      EXPECT_LT(std::abs(plant.state()[kV]), 2e-3) << what;
      EXPECT_LE(max_swing, kSwingBound_rad) << what;
      EXPECT_LE(max_speed, p.v_max_mps + 2e-3) << what;
      EXPECT_LE(max_accel, p.drive.accel_limit_mps2 * (1.0 + 1e-9)) << what;
    }
  }
}

// Any crane, not only the lab's: BrakingMpc with the horizon derived from
// the crane (no block_lengths), within 2 % of the limit in both drive modes.
struct OtherCrane {
  const char* file;
  DriveParams::Mode mode;
};
std::ostream& operator<<(std::ostream& os, const OtherCrane& c) {
  return os << c.file << " " << to_string(c.mode);
}

class OtherCranes : public ::testing::TestWithParam<OtherCrane> {};

TEST_P(OtherCranes, OptimalStopsWithinTwoPercentOfTheLimit) {
  const Crane c = load(GetParam().file, GetParam().mode);
  auto mpc = make_braking_controller("optimal", c.crane, *c.controllers);
  for (double share : {0.3, 1.0}) {
    const State s0 = make_state(0.0, share * c.crane.v_max_mps, 0.0, 0.0);
    BrakingSimOptions o;
    o.duration_s = 60.0;
    const BrakingResult r = simulate_braking(c.crane, *mpc, s0, o);
    EXPECT_TRUE(r.stopped) << share;
    EXPECT_LE(r.max_swing_rad, c.crane.theta_max_rad * 1.025) << share;
    EXPECT_LE(r.max_force_n, c.crane.force_max_n + 1e-9) << share;
    EXPECT_EQ(r.failed_steps, 0) << share;
    const double limit = limit_of(c.crane, s0);
    EXPECT_LE(r.payload_reach_m, 1.02 * limit) << share << " v_max, limit " << limit;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Set, OtherCranes,
    ::testing::Values(
        OtherCrane{"tests/data/cranes/short-rope-1m.yaml", DriveParams::Mode::kForce},
        OtherCrane{"tests/data/cranes/short-rope-1m.yaml", DriveParams::Mode::kVelocity},
        OtherCrane{"tests/data/cranes/heavy-payload-5m.yaml", DriveParams::Mode::kForce},
        OtherCrane{"tests/data/cranes/heavy-payload-5m.yaml", DriveParams::Mode::kVelocity},
        OtherCrane{"tests/data/cranes/weak-drive-10m.yaml", DriveParams::Mode::kForce},
        OtherCrane{"tests/data/cranes/weak-drive-10m.yaml", DriveParams::Mode::kVelocity}));

}  // namespace
}  // namespace craned
