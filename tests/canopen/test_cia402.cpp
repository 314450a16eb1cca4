// CiA 402 statusword table, the enable walk and the unit conversions.
#include <gtest/gtest.h>

#include <numbers>

#include "craned/drivers/canopen/cia402.hpp"

namespace craned::drivers::canopen {
namespace {

TEST(Cia402, StatuswordTable) {
  struct Row {
    std::uint16_t sw;
    Cia402State s;
  };
  const Row rows[] = {
      {0x0000, Cia402State::kNotReadyToSwitchOn},
      {0x0040, Cia402State::kSwitchOnDisabled},
      {0x0021, Cia402State::kReadyToSwitchOn},
      {0x0023, Cia402State::kSwitchedOn},
      {0x0027, Cia402State::kOperationEnabled},
      {0x0007, Cia402State::kQuickStopActive},
      {0x000F, Cia402State::kFaultReactionActive},
      {0x0008, Cia402State::kFault},
      // The same states with bits outside the masks set (voltage, remote, target reached, ...).
      {0x0250, Cia402State::kSwitchOnDisabled},
      {0x0231, Cia402State::kReadyToSwitchOn},
      {0x0233, Cia402State::kSwitchedOn},
      {0x1637, Cia402State::kOperationEnabled},
      {0x0217, Cia402State::kQuickStopActive},
      {0x0218, Cia402State::kFault},
      {0x0238, Cia402State::kFault},
      {0x022F, Cia402State::kFaultReactionActive},
      // Rows the table does not cover.
      {0x0001, Cia402State::kUnknown},
      {0x0061, Cia402State::kUnknown},
  };
  for (const Row& r : rows) {
    EXPECT_EQ(decode_statusword(r.sw), r.s)
        << std::hex << "sw 0x" << r.sw << " -> " << to_string(decode_statusword(r.sw));
  }
}

TEST(Cia402, StatuswordForRoundTrips) {
  for (Cia402State s :
       {Cia402State::kNotReadyToSwitchOn, Cia402State::kSwitchOnDisabled,
        Cia402State::kReadyToSwitchOn, Cia402State::kSwitchedOn, Cia402State::kOperationEnabled,
        Cia402State::kQuickStopActive, Cia402State::kFaultReactionActive, Cia402State::kFault,
        Cia402State::kUnknown}) {
    EXPECT_EQ(decode_statusword(statusword_for(s)), s) << to_string(s);
  }
}

TEST(Cia402, EnableWalk) {
  EXPECT_EQ(enable_walk_controlword(Cia402State::kSwitchOnDisabled), 0x0006);
  EXPECT_EQ(enable_walk_controlword(Cia402State::kReadyToSwitchOn), 0x0007);
  EXPECT_EQ(enable_walk_controlword(Cia402State::kSwitchedOn), 0x000F);
  EXPECT_EQ(enable_walk_controlword(Cia402State::kOperationEnabled), 0x000F);
  EXPECT_EQ(enable_walk_controlword(Cia402State::kQuickStopActive), 0x0000);
  EXPECT_EQ(enable_walk_controlword(Cia402State::kNotReadyToSwitchOn), 0x0000);
  for (Cia402State s :
       {Cia402State::kFault, Cia402State::kFaultReactionActive, Cia402State::kUnknown}) {
    EXPECT_EQ(enable_walk_controlword(s) & 0x0080, 0)
        << "the walk never resets a fault: " << to_string(s);
    EXPECT_EQ(enable_walk_controlword(s), 0x0000);
  }
}

DriveScaling scaling() {
  DriveScaling s;
  s.drum_radius_m = 0.05;
  s.gear_ratio = 10.0;
  s.rated_torque_nm = 0.5;
  s.counts_per_motor_rev = 4096;
  return s;
}

TEST(Cia402, TorqueFromForce) {
  const DriveScaling s = scaling();
  // 10 N * 0.05 m / 10 / 0.5 Nm * 1000 = 100 per mille.
  EXPECT_EQ(s.torque_permille(10.0, 1000), 100);
  EXPECT_EQ(s.torque_permille(-10.0, 1000), -100);
  EXPECT_EQ(s.torque_permille(1.234, 1000), 12);
  EXPECT_NEAR(s.force_n(100), 10.0, 1e-12);
  // Saturation at the configured limit and NaN -> 0.
  EXPECT_EQ(s.torque_permille(1e6, 1500), 1500);
  EXPECT_EQ(s.torque_permille(-1e6, 1500), -1500);
  EXPECT_EQ(s.torque_permille(std::numeric_limits<double>::quiet_NaN(), 1500), 0);
}

TEST(Cia402, VelocityAndPosition) {
  const DriveScaling s = scaling();
  // 0.1 m/s / (2 pi 0.05 m) * 10 * 4096 = 13038.9 counts/s.
  EXPECT_EQ(s.velocity_counts_per_s(0.1), 13038);
  EXPECT_NEAR(s.velocity_mps(13038), 0.1, 1e-5);
  // One drum turn = 2 pi r of travel = 40960 motor counts.
  EXPECT_NEAR(s.position_m(40960), 2 * std::numbers::pi * 0.05, 1e-12);
  EXPECT_EQ(s.position_counts(2 * std::numbers::pi * 0.05), 40960);
  EXPECT_EQ(s.velocity_counts_per_s(1e12), std::numeric_limits<std::int32_t>::max());
}

TEST(Cia402, DirectionInverts) {
  DriveScaling s = scaling();
  s.direction = -1.0;
  EXPECT_EQ(s.torque_permille(10.0, 1000), -100);
  EXPECT_NEAR(s.force_n(-100), 10.0, 1e-12);
  EXPECT_EQ(s.velocity_counts_per_s(0.1), -13038);
  EXPECT_NEAR(s.position_m(-40960), 2 * std::numbers::pi * 0.05, 1e-12);
}

}  // namespace
}  // namespace craned::drivers::canopen
