// SimDrive: the enable state machine, force and velocity modes, quick stop,
// faults. Every error path must end with the power stage off.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "craned/drivers/sim/drive.hpp"
#include "sim_helpers.hpp"

namespace craned::drivers::sim {
namespace {

using test::configure;
using test::kMs;
using test::make_world;

struct DriveRig {
  explicit DriveRig(const std::string& world_yaml = "{}", const std::string& drive_yaml = "{}")
      : world(make_world(world_yaml)), drive(world) {
    world->start(0);
    configure(drive, drive_yaml);
  }
  std::shared_ptr<SimWorld> world;
  SimDrive drive;
};

bool power_off(const SimWorld& w) {
  return w.actuator().mode == Actuator::Mode::kOff;
}

TEST(SimDrive, StartsDisabledAndActivateEnables) {
  DriveRig rig;
  const DriveFeedback before = rig.drive.read(0);
  EXPECT_EQ(before.state, DriveState::kDisabled);
  EXPECT_FALSE(before.header.valid);
  rig.drive.enable(0);  // not active: ignored
  EXPECT_EQ(rig.drive.state(), DriveState::kDisabled);
  ASSERT_TRUE(rig.drive.activate(0).ok);
  const DriveFeedback fb = rig.drive.read(10 * kMs);
  EXPECT_EQ(fb.state, DriveState::kEnabled);
  EXPECT_TRUE(fb.header.valid);
  EXPECT_EQ(fb.header.stamp_ns, 10 * kMs);
  EXPECT_EQ(fb.header.sequence, 11u);                // feedback every 1 ms
  EXPECT_FALSE(SimDrive(rig.world).activate(0).ok);  // never configured
}

TEST(SimDrive, ForceModePushesTheTrolleyWithinTheLimit) {
  DriveRig rig;
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.command_force(0, 5.0);
  DriveFeedback fb = rig.drive.read(kNsPerSecond);
  EXPECT_NEAR(rig.world->plant().momentum(rig.world->state()), 5.0, 1e-9);
  EXPECT_DOUBLE_EQ(fb.force_n, 5.0);
  EXPECT_GT(fb.velocity_mps, 0.15);
  EXPECT_GT(fb.position_m, 0.05);
  rig.drive.command_force(kNsPerSecond, 100.0);  // clipped to force_max_n = 10
  fb = rig.drive.read(kNsPerSecond + 10 * kMs);
  EXPECT_DOUBLE_EQ(fb.force_n, 10.0);
  rig.drive.command_velocity(kNsPerSecond, 0.1);  // wrong mode: refused, counted
  EXPECT_EQ(rig.drive.rejected_commands(), 1u);
}

TEST(SimDrive, DisabledGivesZeroForceAndTheTrolleyCoasts) {
  DriveRig rig("initial_state: {v_mps: 0.2}");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.command_force(0, -8.0);
  rig.drive.disable(100 * kMs);
  EXPECT_TRUE(power_off(*rig.world));
  const double v_at_disable = rig.world->state()[kV];
  const double momentum_at_disable = rig.world->plant().momentum(rig.world->state());
  rig.drive.command_force(150 * kMs, 10.0);  // ignored while disabled
  const DriveFeedback fb = rig.drive.read(2 * kNsPerSecond);
  EXPECT_EQ(fb.state, DriveState::kDisabled);
  EXPECT_EQ(fb.force_n, 0.0);
  // No force: momentum stays what it was at the disable.
  EXPECT_NEAR(rig.world->plant().momentum(rig.world->state()), momentum_at_disable, 1e-9);
  EXPECT_LT(v_at_disable, 0.2);  // the -8 N did act before
}

TEST(SimDrive, ReEnablingWalksThroughEnabling) {
  DriveRig rig("{}", "enable_delay_s: 0.05");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.disable(0);
  rig.drive.enable(10 * kMs);
  EXPECT_EQ(rig.drive.read(20 * kMs).state, DriveState::kEnabling);
  rig.drive.command_force(30 * kMs, 5.0);  // not enabled yet: ignored
  EXPECT_EQ(rig.drive.read(59 * kMs).state, DriveState::kEnabling);
  EXPECT_EQ(rig.drive.read(60 * kMs).state, DriveState::kEnabled);
  EXPECT_EQ(rig.world->state()[kV], 0.0);  // the early command did nothing
}

TEST(SimDrive, QuickStopDeceleratesOnItsRampThenHoldsTheTrolley) {
  DriveRig rig("initial_state: {v_mps: 0.3}", "quick_stop_decel_mps2: 0.3\nquick_stop_hold: true");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.quick_stop(0);
  EXPECT_EQ(rig.drive.state(), DriveState::kQuickStop);
  rig.drive.command_force(10 * kMs, 10.0);  // ignored during the quick stop
  rig.drive.enable(10 * kMs);               // so is enable
  // On the ramp: 0.3 m/s at 0.3 m/s^2 takes 1 s.
  for (TimeNs t = 100 * kMs; t <= 900 * kMs; t += 100 * kMs) {
    const DriveFeedback fb = rig.drive.read(t);
    EXPECT_EQ(fb.state, DriveState::kQuickStop);
    EXPECT_NEAR(fb.velocity_mps, 0.3 - 0.3 * to_seconds(t), 0.01) << "at " << to_seconds(t);
    EXPECT_LT(fb.force_n, 0.0);
  }
  // Then held at rest while the payload swings, still in quick stop.
  double worst = 0.0;
  for (TimeNs t = 1200 * kMs; t <= 5 * kNsPerSecond; t += 50 * kMs) {
    const DriveFeedback fb = rig.drive.read(t);
    EXPECT_EQ(fb.state, DriveState::kQuickStop);
    worst = std::max(worst, std::abs(fb.velocity_mps));
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_GT(std::abs(rig.world->state()[kTheta]) + std::abs(rig.world->state()[kThetaDot]),
            1e-3);  // it does swing
  rig.drive.disable(5 * kNsPerSecond);
  EXPECT_EQ(rig.drive.read(5 * kNsPerSecond).state, DriveState::kDisabled);
  EXPECT_TRUE(power_off(*rig.world));
}

TEST(SimDrive, QuickStopByDefaultSwitchesOffOnceStopped) {
  DriveRig rig("initial_state: {v_mps: 0.3}", "quick_stop_decel_mps2: 0.3");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.quick_stop(0);
  TimeNs stopped_at = -1;
  for (TimeNs t = 10 * kMs; t <= 3 * kNsPerSecond && stopped_at < 0; t += 10 * kMs) {
    const DriveFeedback fb = rig.drive.read(t);
    if (fb.state != DriveState::kQuickStop) {
      stopped_at = t;
      EXPECT_EQ(fb.state, DriveState::kDisabled);
      EXPECT_LE(std::abs(fb.velocity_mps), 0.01);
    }
  }
  ASSERT_GT(stopped_at, 0) << "never stopped";
  EXPECT_GE(to_seconds(stopped_at), 1.0);  // not before the 1 s ramp is through
  EXPECT_LT(to_seconds(stopped_at), 2.0);
  EXPECT_TRUE(power_off(*rig.world));
}

TEST(SimDrive, AFaultEndsWithThePowerOffAndNeedsResetThenEnable) {
  DriveRig rig("initial_state: {v_mps: 0.1}", "enable_delay_s: 0");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.command_force(0, 5.0);
  rig.drive.inject_fault(100 * kMs, 0x2310);
  EXPECT_TRUE(power_off(*rig.world));
  DriveFeedback fb = rig.drive.read(200 * kMs);
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, 0x2310u);
  EXPECT_EQ(fb.force_n, 0.0);
  rig.drive.enable(200 * kMs);  // latched: enable does not leave the fault
  rig.drive.disable(200 * kMs);
  rig.drive.command_force(200 * kMs, 5.0);
  EXPECT_EQ(rig.drive.read(300 * kMs).state, DriveState::kFault);
  EXPECT_TRUE(power_off(*rig.world));
  rig.drive.fault_reset(300 * kMs);
  fb = rig.drive.read(300 * kMs);
  EXPECT_EQ(fb.state, DriveState::kDisabled);  // reset alone does not enable
  EXPECT_EQ(fb.fault_code, 0u);
  rig.drive.enable(300 * kMs);
  EXPECT_EQ(rig.drive.read(300 * kMs).state, DriveState::kEnabled);
}

TEST(SimDrive, ANonFiniteCommandTrips) {
  DriveRig rig;
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.command_force(0, 3.0);
  rig.drive.command_force(10 * kMs, std::numeric_limits<double>::quiet_NaN());
  const DriveFeedback fb = rig.drive.read(20 * kMs);
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultCommandNotFinite);
  EXPECT_TRUE(power_off(*rig.world));
}

TEST(SimDrive, OverspeedTrips) {
  DriveRig rig("initial_state: {v_mps: 0.5}", "overspeed_mps: 0.55");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.command_force(0, 10.0);
  const DriveFeedback fb = rig.drive.read(2 * kNsPerSecond);
  EXPECT_EQ(fb.state, DriveState::kFault);
  EXPECT_EQ(fb.fault_code, kFaultOverspeed);
  EXPECT_TRUE(power_off(*rig.world));
}

TEST(SimDrive, ActivateRefusesAFaultedDriveAndDeactivateAlwaysDisables) {
  DriveRig rig;
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.deactivate(10 * kMs);
  EXPECT_EQ(rig.drive.state(), DriveState::kDisabled);
  EXPECT_TRUE(power_off(*rig.world));
  EXPECT_FALSE(rig.drive.read(20 * kMs).header.valid);
  rig.drive.inject_fault(20 * kMs, 0x1000);
  const Result r = rig.drive.activate(30 * kMs);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("0x1000"), std::string::npos) << r.message;
  EXPECT_NE(rig.drive.state(), DriveState::kEnabled);
  rig.drive.fault_reset(40 * kMs);  // the operator acknowledges
  EXPECT_TRUE(rig.drive.activate(50 * kMs).ok);
}

TEST(SimDrive, VelocityModeFollowsTheSetpoint) {
  DriveRig rig("{}", "mode: velocity\nvelocity_gain_n_per_mps: 200");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.command_velocity(0, 0.2);
  rig.drive.command_force(0, 5.0);  // wrong mode: refused
  EXPECT_EQ(rig.drive.rejected_commands(), 1u);
  double v_sum = 0.0;
  int n = 0;
  for (TimeNs t = 4 * kNsPerSecond; t < 6 * kNsPerSecond; t += 10 * kMs, ++n) {
    v_sum += rig.drive.read(t).velocity_mps;
  }
  // The swinging payload pulls on the P loop; on average it holds the speed.
  EXPECT_NEAR(v_sum / n, 0.2, 0.01);
  rig.drive.command_velocity(6 * kNsPerSecond, 5.0);  // clipped to v_max = 0.3
  EXPECT_LT(rig.drive.read(12 * kNsPerSecond).velocity_mps, 0.32);
}

TEST(SimDrive, RejectsBadParametersNamingTheKey) {
  auto world = make_world("{}");
  SimDrive drive(world);
  auto key_of = [&](const std::string& text) -> std::string {
    try {
      configure(drive, text);
    } catch (const config::ConfigError& e) {
      return e.key_path();
    }
    return "(no error)";
  };
  EXPECT_EQ(key_of("mode: torque"), "mode");
  EXPECT_EQ(key_of("force_limit_n: 0"), "force_limit_n");
  EXPECT_EQ(key_of("overspeed_mps: 0.2"), "overspeed_mps");  // below the 0.3 m/s limit
  EXPECT_EQ(key_of("quick_stop: 1"), "quick_stop");
  EXPECT_EQ(key_of("quick_stop_decel_mps2: -1"), "quick_stop_decel_mps2");
  EXPECT_EQ(key_of("quick_stop_hold: 1"), "quick_stop_hold");
  EXPECT_EQ(key_of("mode: velocity"), "(no error)");
}

}  // namespace
}  // namespace craned::drivers::sim
