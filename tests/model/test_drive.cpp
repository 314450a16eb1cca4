// The travel drive (crane.drive): the strict `drive:` section, and the
// speed-controlled drive (velocity mode) of DrivenPlant on the nonlinear
// plant: its lag, its acceleration, jerk and torque limits, and the linear
// acceleration-input model the controllers plan with.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "craned/model/crane_params.hpp"
#include "craned/model/linear_model.hpp"
#include "craned/model/plant.hpp"

using namespace craned;
using ::testing::HasSubstr;

namespace {

const std::string kCrane =
    "crane:\n"
    "  trolley_mass_kg: 20.0\n"
    "  payload_mass_kg: 5.0\n"
    "  rope_length_m: 1.6\n"
    "  gravity_mps2: 9.8\n"
    "  period_s: 0.05\n"
    "  theta_max_rad: 0.02\n"
    "  force_max_n: 10.0\n"
    "  v_max_mps: 0.3\n";

CraneParams parse(const std::string& drive) {
  auto root = config::MapReader::from_string(kCrane + drive, "crane.yaml");
  auto section = root.map("crane");
  return read_crane_params(section);
}

std::string error_of(const std::string& drive) {
  try {
    parse(drive);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kSpeedDrive =
    "  drive:\n"
    "    mode: velocity\n"
    "    speed_lag_s: 0.05\n"
    "    accel_limit_mps2: 0.3\n"
    "    jerk_limit_mps3: 100.0\n";

CraneParams speed_crane() {
  return parse(kSpeedDrive);
}

TEST(DriveConfig, ForceIsTheDefaultAndVelocityReadsTheSpeedLoop) {
  EXPECT_FALSE(parse("").velocity_mode());
  EXPECT_FALSE(parse("  drive: {mode: force}\n").velocity_mode());
  const CraneParams p = speed_crane();
  EXPECT_TRUE(p.velocity_mode());
  EXPECT_DOUBLE_EQ(p.drive.speed_lag_s, 0.05);
  EXPECT_DOUBLE_EQ(p.drive.accel_limit_mps2, 0.3);
  EXPECT_DOUBLE_EQ(p.drive.jerk_limit_mps3, 100.0);
  // The swing of a payload under a trolley held by a speed loop: sqrt(g / l).
  EXPECT_NEAR(p.swing_frequency_radps(), std::sqrt(9.8 / 1.6), 1e-12);
  EXPECT_NEAR(p.stopping_deceleration_mps2(), std::min(0.3, 9.8 * 0.02), 1e-12);
}

TEST(DriveConfig, BadDriveSectionsNameTheKey) {
  EXPECT_THAT(error_of("  drive: {mode: torque}\n"), HasSubstr("crane.drive.mode"));
  EXPECT_THAT(error_of("  drive: {mode: velocity}\n"), HasSubstr("speed_lag_s"));
  EXPECT_THAT(error_of(kSpeedDrive + "    gain: 3\n"), HasSubstr("gain"));
  EXPECT_THAT(error_of("  drive: {mode: velocity, speed_lag_s: .nan, accel_limit_mps2: 0.3, "
                       "jerk_limit_mps3: 100}\n"),
              HasSubstr("speed_lag_s"));
  // A ramp rounding longer than a tenth of a period: the plans would be late.
  EXPECT_THAT(error_of("  drive: {mode: velocity, speed_lag_s: 0.05, accel_limit_mps2: 0.3, "
                       "jerk_limit_mps3: 10}\n"),
              HasSubstr("jerk_limit_mps3"));
  // 20 kg x 0.6 m/s^2 + 5 kg g 0.02 = 13 N > 10 N: the drive cannot hold its ramp.
  EXPECT_THAT(error_of("  drive: {mode: velocity, speed_lag_s: 0.05, accel_limit_mps2: 0.6, "
                       "jerk_limit_mps3: 1000}\n"),
              HasSubstr("accel_limit_mps2"));
}

TEST(DriveConfig, FingerprintSeparatesTheModesAndKeepsForceModeAsItWas) {
  const CraneParams force = parse("");
  CraneParams force_with_loop = parse(
      "  drive: {mode: force, speed_lag_s: 0.05, accel_limit_mps2: 0.3, jerk_limit_mps3: 100}\n");
  EXPECT_EQ(fingerprint(force), fingerprint(force_with_loop));  // the loop does not act
  CraneParams speed = speed_crane();
  EXPECT_NE(fingerprint(force), fingerprint(speed));
  CraneParams slower = speed;
  slower.drive.speed_lag_s = 0.06;
  EXPECT_NE(fingerprint(speed), fingerprint(slower));
  // --drive velocity on a crane without a speed loop is refused, naming it.
  CraneParams p = force;
  EXPECT_THROW(set_drive_mode(p, DriveParams::Mode::kVelocity), std::invalid_argument);
  set_drive_mode(force_with_loop, DriveParams::Mode::kVelocity);
  EXPECT_TRUE(force_with_loop.velocity_mode());
}

TEST(SpeedDrive, SmallStepFollowsTheFirstOrderLag) {
  const CraneParams p = speed_crane();
  DrivenPlant d(p);
  // 5 mm/s: the loop asks for at most 0.1 m/s^2, inside the acceleration
  // limit; the jerk limit costs 1 ms. v(tau) = 63 %, v(3 tau) = 95 %.
  double v_tau = 0.0;
  for (int k = 1; k <= 150; ++k) {
    d.advance(0.005, 0.001);
    if (k == 50) v_tau = d.state()[kV];
  }
  EXPECT_NEAR(v_tau / 0.005, 1.0 - std::exp(-1.0), 0.02);
  EXPECT_NEAR(d.state()[kV] / 0.005, 1.0 - std::exp(-3.0), 0.02);
}

TEST(SpeedDrive, LargeStepRampsAtTheLimitsAndSwingsThePayloadBack) {
  const CraneParams p = speed_crane();
  DrivenPlant d(p);
  double max_a = 0.0, max_jerk = 0.0, a_prev = 0.0, min_theta = 0.0;
  for (int k = 0; k < 2000; ++k) {
    d.advance(0.3, 0.001);
    const double a = d.acceleration_mps2();
    max_a = std::max(max_a, std::abs(a));
    max_jerk = std::max(max_jerk, std::abs(a - a_prev) / 0.001);
    a_prev = a;
    min_theta = std::min(min_theta, d.state()[kTheta]);
    EXPECT_LE(std::abs(d.force_n()), p.force_max_n + 1e-12);
  }
  EXPECT_NEAR(max_a, 0.3, 1e-12);             // the ramp acts ...
  EXPECT_LE(max_jerk, 100.0 * (1.0 + 1e-9));  // ... rounded by the jerk limit
  EXPECT_NEAR(d.state()[kV], 0.3, 1e-3);
  // Accelerating at a swings the payload back to about -2 a / g at most.
  EXPECT_LT(min_theta, -0.3 / 9.8);
  EXPECT_GT(min_theta, -2.0 * 0.3 / 9.8 - 1e-3);
}

TEST(SpeedDrive, TheTorqueLimitCapsTheAcceleration) {
  CraneParams p = speed_crane();
  p.force_max_n = 2.0;  // below what 0.3 m/s^2 needs (6 N)
  DrivenPlant d(p);
  for (int k = 0; k < 500; ++k) {
    d.advance(0.3, 0.001);
    ASSERT_LE(std::abs(d.force_n()), 2.0 + 1e-12);
  }
  EXPECT_LT(d.state()[kV], 0.5 * 2.0 / 20.0 * 1.01);  // at most F_max / M for 0.5 s
}

TEST(SpeedDrive, LinearAccelerationInputModelTracksTheNonlinearDrive) {
  // The controllers' model (theta'' = -(g/l) theta - a/l, a = (u - v)/tau)
  // against the nonlinear plant with the real drive, inside its limits.
  CraneParams p = speed_crane();
  p.drive.jerk_limit_mps3 = 1e4;  // the model has no jerk limit
  DrivenPlant d(p);
  const LinearModel m = discrete_model(p);
  State lin = State::Zero();
  double worst_theta = 0.0, worst_v = 0.0;
  for (int k = 0; k < 200; ++k) {  // 10 s of a setpoint that wanders gently
    const double u = 0.01 * std::sin(0.7 * k * p.period_s);
    d.advance(u, p.period_s);
    lin = m.A * lin + m.B * u;
    worst_theta = std::max(worst_theta, std::abs(lin[kTheta] - d.state()[kTheta]));
    worst_v = std::max(worst_v, std::abs(lin[kV] - d.state()[kV]));
  }
  EXPECT_LT(worst_theta, 2e-5);
  EXPECT_LT(worst_v, 2e-5);
  // The planning model's input is the lead w = u - v: the same motion.
  const LinearModel plan = planning_model(p);
  State a = make_state(0.0, 0.1, 0.003, -0.01), b = a;
  for (int k = 0; k < 20; ++k) {
    const double w = 0.002 * (k % 3 - 1);
    a = plan.A * a + plan.B * w;
    b = m.A * b + m.B * drive_command(p, b, w);
  }
  EXPECT_LT((a - b).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(planning_input_limit(p), 0.05 * 0.3);
}

TEST(SpeedDrive, SimAndOfflineDriveShareOneSpeedLoop) {
  const CraneParams p = speed_crane();
  // The lag asks for (u - v)(1 - e^-h/tau)/h; limited, then slewed.
  const double h = 0.001;
  EXPECT_NEAR(speed_loop_acceleration(p.drive, 0.001, 0.0, 0.0, h),
              0.001 * -std::expm1(-h / 0.05) / h, 1e-15);
  EXPECT_DOUBLE_EQ(speed_loop_acceleration(p.drive, 1.0, 0.0, 0.0, h), 100.0 * h);
  EXPECT_DOUBLE_EQ(speed_loop_acceleration(p.drive, 1.0, 0.0, 0.3, h), 0.3);
  EXPECT_DOUBLE_EQ(speed_loop_acceleration(p.drive, -1.0, 0.0, 0.3, h), 0.3 - 100.0 * h);
}

}  // namespace
