// CiA 402 homing (mode 6) of the trolley drive against the simulated drive
// on the virtual bus: the SDO mode switches stepped by the RT calls, homing
// attained, homing error, timeout, abort, and the reference lost on a reboot.
#include <gtest/gtest.h>

#include "bench.hpp"

namespace craned::drivers::canopen {
namespace {

using testing::Bench;
using testing::kMs;
using testing::test_drive_config;
using testing::test_scaling;

HomingParameters switch_homing() {
  HomingParameters h;
  h.method = 19;  // a home switch (the sim: any method but 35/37 seeks home_switch_m)
  h.switch_speed_mps = 0.05;
  h.zero_speed_mps = 0.01;
  h.acceleration_mps2 = 0.2;
  h.home_offset_m = 0.25;
  h.timeout_s = 20.0;
  return h;
}

struct HomingTest : ::testing::Test {
  Bench bench;
  Cia402Drive drive{bench.env()};

  /// Replaces the bench's drive by one with a reference switch at `switch_m`
  /// whose incremental position starts at 0 where the trolley stands (x0).
  void with_switch(double switch_m, double x0) {
    sim::SimDriveConfig dc;
    dc.node = 1;
    dc.scaling = test_scaling();
    dc.home_switch_m = switch_m;
    dc.position_zero_m = x0;
    bench.x_m = x0;
    bench.sim_drive = std::make_unique<sim::SimCia402Drive>(bench.devices, dc);
    bench.sim_drive->set_feedback(x0, 0.0, bench.now());
    bench.sim_drive->boot(bench.now());
    bench.pump();
  }
  void activate(const HomingParameters& h) {
    drive.configure(test_drive_config());
    ASSERT_TRUE(drive.configure_homing(h).ok);
    const Result r = drive.activate(bench.now());
    ASSERT_TRUE(r.ok) << r.message;
  }
  /// Loop cycles (read, then a 0 N command while enabled) until the homing
  /// leaves kRunning or `max_cycles` passed.
  DriveFeedback run(int max_cycles) {
    DriveFeedback fb;
    for (int i = 0; i < max_cycles; ++i) {
      bench.cycles(1, [&](TimeNs t) {
        fb = drive.read(t);
        if (fb.state == DriveState::kEnabled) drive.command_force(t, 0.0);
      });
      if (fb.homing != DriveHoming::kRunning) break;
    }
    return fb;
  }
  /// `n` loop cycles whatever happens.
  DriveFeedback settle(int n) {
    DriveFeedback fb;
    bench.cycles(n, [&](TimeNs t) {
      fb = drive.read(t);
      if (fb.state == DriveState::kEnabled) drive.command_force(t, 0.0);
    });
    return fb;
  }
};

TEST_F(HomingTest, ActivateWritesTheHomingObjects) {
  with_switch(1.0, 0.4);
  activate(switch_homing());
  auto& od = bench.sim_drive->od();
  const DriveScaling k = test_scaling();
  EXPECT_EQ(static_cast<std::int8_t>(od.get(kObjHomingMethod, 0)), 19);
  EXPECT_EQ(od.get(kObjHomingSpeeds, 1), static_cast<std::uint32_t>(k.velocity_counts_per_s(0.05)));
  EXPECT_EQ(od.get(kObjHomingSpeeds, 2), static_cast<std::uint32_t>(k.velocity_counts_per_s(0.01)));
  EXPECT_EQ(od.get(kObjHomingAccel, 0), k.decel_counts_per_s2(0.2));
  EXPECT_EQ(static_cast<std::int32_t>(od.get(kObjHomeOffset, 0)), k.position_counts(0.25));
  EXPECT_EQ(drive.read(bench.now()).homing, DriveHoming::kIdle);
}

TEST_F(HomingTest, HomesOnTheSwitchAndReturnsToTheCyclicMode) {
  with_switch(1.0, 0.4);
  activate(switch_homing());
  EXPECT_NEAR(drive.read(bench.now()).position_m, 0.0, 1e-3) << "incremental: 0 at power-up";
  ASSERT_TRUE(drive.start_homing(bench.now()));
  EXPECT_FALSE(drive.start_homing(bench.now())) << "already running";
  DriveFeedback fb = run(20);
  EXPECT_EQ(fb.homing, DriveHoming::kRunning);
  EXPECT_EQ(bench.sim_drive->mode(), kModeHoming);
  EXPECT_TRUE(bench.sim_drive->homing_running());
  EXPECT_GT(bench.v_mps, 0.02) << "moving towards the switch at +x";
  drive.command_force(bench.now(), 50.0);  // ignored while homing
  EXPECT_EQ(static_cast<std::int16_t>(bench.sim_drive->od().get(kObjTargetTorque, 0)), 0);
  fb = run(600);
  ASSERT_EQ(fb.homing, DriveHoming::kAttained) << fault_text(fb.fault_code);
  EXPECT_EQ(fb.state, DriveState::kEnabled);
  EXPECT_EQ(fb.fault_code, 0U);
  EXPECT_EQ(bench.sim_drive->mode(), kModeCst) << "back in the cyclic mode";
  // The position is referenced: the switch (x = 1.0) reads home_offset 0.25.
  fb = settle(2);
  EXPECT_NEAR(fb.position_m, bench.x_m - 1.0 + 0.25, 2e-3);
  // Under command again.
  bench.cycles(4, [&](TimeNs t) {
    drive.read(t);
    drive.command_force(t, 10.0);
  });
  EXPECT_NE(static_cast<std::int16_t>(bench.sim_drive->od().get(kObjTargetTorque, 0)), 0);
}

TEST_F(HomingTest, HomingOnTheCurrentPositionNeedsNoMotion) {
  with_switch(1.0, 0.4);
  HomingParameters h = switch_homing();
  h.method = 37;
  activate(h);
  ASSERT_TRUE(drive.start_homing(bench.now()));
  const DriveFeedback fb = run(100);
  ASSERT_EQ(fb.homing, DriveHoming::kAttained);
  EXPECT_NEAR(fb.position_m, 0.25, 2e-3);
  EXPECT_NEAR(bench.x_m, 0.4, 2e-3);
}

TEST_F(HomingTest, StatuswordHomingErrorLatchesAFaultAndStopsTheDrive) {
  with_switch(1.0, 0.4);
  activate(switch_homing());
  bench.sim_drive->inject(sim::DriveFault::kHomingError, bench.now());
  ASSERT_TRUE(drive.start_homing(bench.now()));
  DriveFeedback fb = run(100);
  EXPECT_EQ(fb.homing, DriveHoming::kError);
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultHomingError);
  fb = settle(40);
  EXPECT_NE(bench.sim_drive->state(), Cia402State::kOperationEnabled);
  EXPECT_EQ(bench.sim_drive->mode(), kModeCst) << "the cyclic mode is restored after a failure";
  // A fault reset and enable bring it back under command, unhomed.
  drive.fault_reset(bench.now());
  drive.enable(bench.now());
  fb = settle(20);
  EXPECT_EQ(fb.state, DriveState::kEnabled) << fault_text(fb.fault_code);
  EXPECT_EQ(fb.homing, DriveHoming::kError);
}

TEST_F(HomingTest, NoSwitchFoundInTimeIsATimeout) {
  with_switch(100.0, 0.4);  // far away: 0.05 m/s never gets there in 2 s
  HomingParameters h = switch_homing();
  h.timeout_s = 2.0;
  activate(h);
  ASSERT_TRUE(drive.start_homing(bench.now()));
  DriveFeedback fb = run(60);
  EXPECT_EQ(fb.homing, DriveHoming::kError);
  EXPECT_EQ(fb.fault_code, kFaultHomingTimeout);
  EXPECT_EQ(fb.state, DriveState::kFault);
  fb = settle(60);  // stopped on the drive's quick-stop ramp
  EXPECT_LT(std::abs(bench.v_mps), 0.01);
  EXPECT_NE(bench.sim_drive->state(), Cia402State::kOperationEnabled);
}

TEST_F(HomingTest, AQuickStopAbortsTheHoming) {
  with_switch(1.0, 0.4);
  activate(switch_homing());
  ASSERT_TRUE(drive.start_homing(bench.now()));
  run(20);
  drive.quick_stop(bench.now());
  const DriveFeedback fb = settle(40);
  EXPECT_EQ(fb.homing, DriveHoming::kError);
  EXPECT_EQ(fb.fault_code, kFaultHomingAborted);
  EXPECT_LT(std::abs(bench.v_mps), 0.01);
}

TEST_F(HomingTest, ARebootLosesTheReference) {
  with_switch(1.0, 0.4);
  HomingParameters h = switch_homing();
  h.method = 37;
  activate(h);
  ASSERT_TRUE(drive.start_homing(bench.now()));
  ASSERT_EQ(run(100).homing, DriveHoming::kAttained);
  bench.sim_drive->boot(bench.now());
  const DriveFeedback fb = settle(2);
  EXPECT_EQ(fb.homing, DriveHoming::kIdle);
  EXPECT_EQ(fb.fault_code, kFaultDriveRebooted);
}

TEST_F(HomingTest, StartIsRefusedWithoutConfigurationOrWhenNotEnabled) {
  drive.configure(test_drive_config());
  ASSERT_TRUE(drive.activate(bench.now()).ok);
  EXPECT_FALSE(drive.start_homing(bench.now())) << "no homing configured";
  Cia402Drive other{bench.env()};
  EXPECT_FALSE(other.configure_homing(HomingParameters{0, 0.05, 0.01, 0.1, 0.0, 10.0}).ok)
      << "method 0 is no homing";
}

}  // namespace
}  // namespace craned::drivers::canopen
