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

// A controller that commands `force_n` every `step` from `from` to `to`
// (inclusive), as the loop does once per cycle.
void hold_force(SimDrive& d, double force_n, TimeNs from, TimeNs to, TimeNs step = 50 * kMs) {
  for (TimeNs t = from; t <= to; t += step) d.command_force(t, force_n);
}
void hold_velocity(SimDrive& d, double v_mps, TimeNs from, TimeNs to, TimeNs step = 50 * kMs) {
  for (TimeNs t = from; t <= to; t += step) d.command_velocity(t, v_mps);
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
  hold_force(rig.drive, 5.0, 0, kNsPerSecond - 50 * kMs);
  DriveFeedback fb = rig.drive.read(kNsPerSecond);
  EXPECT_EQ(fb.state, DriveState::kEnabled);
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
  hold_force(rig.drive, 10.0, 0, 2 * kNsPerSecond);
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

// Velocity mode is a speed-controlled inverter (CiA 402 CSV): its speed loop
// (lag, acceleration and jerk limits) is the one the offline tools run
// (craned::DrivenPlant), so the daemon's simulated crane and crane-brake's
// agree tick for tick.
TEST(SimDrive, VelocityModeIsTheSpeedControlledInverterOfTheModel) {
  DriveRig rig("{}",
               "mode: velocity\nenable_delay_s: 0\nspeed_lag_s: 0.08\naccel_limit_mps2: 0.25\n"
               "jerk_limit_mps3: 20");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  rig.drive.command_force(0, 5.0);  // wrong mode: refused
  EXPECT_EQ(rig.drive.rejected_commands(), 1u);
  CraneParams crane = test::paper_crane();
  crane.drive.mode = DriveParams::Mode::kVelocity;
  crane.drive.speed_lag_s = 0.08;
  crane.drive.accel_limit_mps2 = 0.25;
  crane.drive.jerk_limit_mps3 = 20.0;
  DrivenPlant model(crane);
  double v_prev = 0.0, a_prev = 0.0, max_accel = 0.0, max_jerk = 0.0;
  for (int k = 0; k < 120; ++k) {  // 6 s: up to 0.2 m/s, then down to -0.1 m/s
    const TimeNs t = k * 50 * kMs;
    const double setpoint = k < 60 ? 0.2 : -0.1;
    rig.drive.command_velocity(t, setpoint);
    model.advance(setpoint, 0.05);
    for (TimeNs tick = t + kMs; tick <= t + 50 * kMs; tick += kMs) {
      const double v = rig.drive.read(tick).velocity_mps;
      const double a = (v - v_prev) / 1e-3;
      max_accel = std::max(max_accel, std::abs(a));
      if (tick > kMs) max_jerk = std::max(max_jerk, std::abs(a - a_prev) / 1e-3);
      v_prev = v;
      a_prev = a;
    }
    const State s = rig.world->state();
    ASSERT_NEAR(s[kV], model.state()[kV], 1e-6) << "at " << to_seconds(t + 50 * kMs) << " s";
    ASSERT_NEAR(s[kTheta], model.state()[kTheta], 1e-6);
  }
  // The ramp: never steeper than the drive's limits (with the RK4 rounding of
  // a 1 ms difference), and it reached both setpoints.
  EXPECT_LE(max_accel, 0.25 * 1.02);
  EXPECT_GE(max_accel, 0.25 * 0.98);  // the limit is what acts on a 0.3 m/s step
  EXPECT_LE(max_jerk, 20.0 * 1.1);
  EXPECT_NEAR(rig.world->state()[kV], -0.1, 0.002);
  EXPECT_EQ(rig.drive.state(), DriveState::kEnabled);
  hold_velocity(rig.drive, 5.0, 6 * kNsPerSecond, 12 * kNsPerSecond);  // clipped to v_max = 0.3
  EXPECT_LT(rig.drive.read(12 * kNsPerSecond).velocity_mps, 0.301);
}

TEST(SimDrive, VelocityModeNeedsTheSpeedLoopAndKeepsTheTorqueLimit) {
  // The paper's crane gives no crane.drive speed loop: velocity mode must name it.
  auto world = test::make_world("{}");
  SimDrive drive(world);
  try {
    configure(drive, "mode: velocity");
    FAIL() << "accepted velocity mode without a speed loop";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("speed_lag_s"), std::string::npos) << e.what();
  }
  // A weak power stage: the inverter asks for 2 m/s^2, the torque limit of
  // 2 N gives at most 2 / 20 kg = 0.1 m/s^2 (the trolley gets what it gives).
  DriveRig rig("{}",
               "mode: velocity\nenable_delay_s: 0\nforce_limit_n: 2\nspeed_lag_s: 0.05\n"
               "accel_limit_mps2: 2\njerk_limit_mps3: 1000");
  ASSERT_TRUE(rig.drive.activate(0).ok);
  hold_velocity(rig.drive, 0.3, 0, kNsPerSecond);
  const DriveFeedback fb = rig.drive.read(kNsPerSecond);
  EXPECT_LE(std::abs(fb.force_n), 2.0 + 1e-12);
  EXPECT_LT(fb.velocity_mps, 0.11);
  EXPECT_GT(fb.velocity_mps, 0.05);
}

// ---------------------------------------------------------------- command timeout
//
// The drive's own stall rule (drive.hpp "Command timeout"): the trolley at
// v_max (0.3 m/s) towards the person of the paper's scenario (a box, face at
// 1.2 m), a controller commanding every 50 ms that stalls after `last_s`
// for `stall_s`, then calls again. The world is advanced lazily, so the
// first call after the stall integrates the whole gap in one go: the quick
// stop must begin at the tick of last command + timeout inside it.

constexpr const char* kMovingWorld =
    "initial_state: {v_mps: 0.3}\n"
    "obstacles: [{shape: box, x_m: 1.4, y_m: 0.0, width_m: 0.4, length_m: 0.4}]";

struct StallRig : DriveRig {
  explicit StallRig(const std::string& drive_yaml = "{}") : DriveRig(kMovingWorld, drive_yaml) {
    EXPECT_TRUE(drive.activate(0).ok);
  }
  /// 0 N (coasting at v_max, no swing) every 50 ms from 0, the last one at `last`.
  void cruise_until(TimeNs last) {
    hold_force(drive, 0.0, 0, last - 1);
    drive.command_force(last, 0.0);
  }
};

class SimDriveStall : public ::testing::TestWithParam<double> {};

TEST_P(SimDriveStall, TheDriveQuickStopsAtLastCommandPlusTimeoutInsideTheGap) {
  const double stall_s = GetParam();
  const double timeout_s = 0.15;             // the default: 3 periods of 0.05 s
  const TimeNs last = 1000 * kMs + 300'000;  // off the 1 ms tick grid on purpose
  const TimeNs resume = last + from_seconds(stall_s);
  const TimeNs deadline = last + from_seconds(timeout_s);
  const TimeNs tick = kMs;
  const TimeNs first_tick_after = (deadline + tick - 1) / tick * tick;

  StallRig rig;
  rig.cruise_until(last);
  const double x_last = rig.world->state()[kX];
  const DriveFeedback fb = rig.drive.read(resume);  // one call integrates the whole gap

  // The reference: the same crane, commanded the same, with a quick stop
  // commanded at exactly the tick the timeout must use (or none at all),
  // holding at rest after the ramp as the timeout's does.
  StallRig ref("quick_stop_hold: true");
  ref.cruise_until(last);
  const bool times_out = stall_s >= timeout_s;
  if (times_out) ref.drive.quick_stop(first_tick_after);
  ref.world->advance_to(resume);

  // Bit for bit the reference's trajectory: the ramp began at that tick.
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(rig.world->state()[i], ref.world->state()[i]) << "state " << i;
  }
  if (!times_out) {
    // A stall shorter than the timeout changes nothing.
    EXPECT_EQ(fb.state, DriveState::kEnabled);
    EXPECT_EQ(fb.fault_code, 0u);
    EXPECT_FALSE(rig.drive.command_timeout_at().has_value());
    rig.drive.command_force(resume, 2.0);
    EXPECT_DOUBLE_EQ(rig.world->actuator().force_n, 2.0);
    return;
  }
  ASSERT_TRUE(rig.drive.command_timeout_at().has_value());
  EXPECT_EQ(*rig.drive.command_timeout_at(), first_tick_after);
  EXPECT_EQ(fb.fault_code, kFaultCommandTimeout) << "the feedback says why";

  // Physics: 0.3 m/s at the ramp's 0.3 m/s^2 takes 1 s after the deadline.
  const double a = 0.3, v0 = 0.3;
  const double tau = to_seconds(resume - first_tick_after);
  const CraneParams& crane = rig.world->crane();
  const State& s = rig.world->state();
  const double x_deadline = x_last + v0 * to_seconds(first_tick_after - last);
  if (tau < v0 / a) {
    EXPECT_EQ(fb.state, DriveState::kQuickStop) << "still on the ramp";
    EXPECT_NEAR(fb.velocity_mps, v0 - a * tau, 0.01);
    EXPECT_NEAR(s[kX], x_deadline + v0 * tau - 0.5 * a * tau * tau, 0.01);
    rig.drive.fault_reset(resume);  // on the ramp: not acknowledged yet
    EXPECT_EQ(rig.drive.state(), DriveState::kQuickStop);
  } else {
    ASSERT_GT(tau, v0 / a + 1.0) << "pick stalls clear of the ramp's end";
    EXPECT_EQ(fb.state, DriveState::kQuickStop) << "held at rest, latched";
    EXPECT_EQ(rig.world->actuator().mode, Actuator::Mode::kQuickStop);
    // Held at rest where the ramp puts it, against the swinging payload.
    EXPECT_LT(std::abs(s[kV]), 0.01);
    const double x_rest = x_deadline + v0 * v0 / (2 * a);
    EXPECT_NEAR(s[kX], x_rest, 0.02);
  }
  // No collision: the payload's front edge stays short of the person's face.
  const double front = s[kX] + crane.rope_length_m * std::sin(s[kTheta]) + 0.05;
  EXPECT_LT(front, 1.2);

  // Latched: commands and enable() alone do not restart it.
  for (TimeNs t = resume; t <= resume + 500 * kMs; t += 50 * kMs) {
    rig.drive.command_force(t, 10.0);
    rig.drive.enable(t);
  }
  EXPECT_NE(rig.world->actuator().mode, Actuator::Mode::kForce);
  const TimeNs later = resume + 3 * kNsPerSecond;
  DriveFeedback held = rig.drive.read(later);
  EXPECT_EQ(held.state, DriveState::kQuickStop) << "holding at rest";
  EXPECT_EQ(held.fault_code, kFaultCommandTimeout);
  EXPECT_LT(std::abs(held.velocity_mps), 0.01);
  // The operator's reset and enable do; then the timeout is armed again.
  rig.drive.fault_reset(later);
  EXPECT_EQ(rig.drive.read(later).state, DriveState::kDisabled);
  rig.drive.enable(later);
  const TimeNs enabled = later + 20 * kMs;  // enable_delay_s
  ASSERT_EQ(rig.drive.read(enabled).state, DriveState::kEnabled);
  rig.drive.command_force(enabled, 3.0);
  EXPECT_DOUBLE_EQ(rig.world->actuator().force_n, 3.0);
  const DriveFeedback again = rig.drive.read(enabled + 200 * kMs);
  EXPECT_NE(again.state, DriveState::kEnabled);
  EXPECT_EQ(again.fault_code, kFaultCommandTimeout);
  EXPECT_EQ(*rig.drive.command_timeout_at(), (enabled + 150 * kMs + tick - 1) / tick * tick);
}

INSTANTIATE_TEST_SUITE_P(Stalls, SimDriveStall, ::testing::Values(0.1, 0.3, 1.1, 5.0),
                         [](const ::testing::TestParamInfo<double>& i) {
                           return "stall_" + std::to_string(static_cast<int>(i.param * 1000)) +
                                  "ms";
                         });

TEST(SimDrive, CommandTimeoutIsArmedByTheEnableAndWorksInVelocityMode) {
  // Enabled, but the controller never commands: 3 periods later it stops.
  const std::string speed =
      "mode: velocity\nspeed_lag_s: 0.05\naccel_limit_mps2: 0.4\njerk_limit_mps3: 100";
  StallRig rig(speed);
  rig.drive.read(140 * kMs);
  EXPECT_EQ(rig.drive.state(), DriveState::kEnabled);
  rig.drive.read(151 * kMs);
  EXPECT_EQ(rig.drive.state(), DriveState::kQuickStop);
  EXPECT_EQ(*rig.drive.command_timeout_at(), 150 * kMs);
  // Commands of the wrong mode are no sign of life either.
  StallRig wrong(speed);
  hold_force(wrong.drive, 0.0, 0, 1000 * kMs);
  EXPECT_NE(wrong.drive.state(), DriveState::kEnabled);
  EXPECT_EQ(wrong.drive.read(1000 * kMs).fault_code, kFaultCommandTimeout);
  EXPECT_EQ(*wrong.drive.command_timeout_at(), 150 * kMs);
  // Re-enabling after a disable arms it from the moment the power is on.
  DriveRig re("{}", "enable_delay_s: 0.02");
  ASSERT_TRUE(re.drive.activate(0).ok);
  hold_force(re.drive, 0.0, 0, 100 * kMs);
  re.drive.disable(100 * kMs);
  re.drive.read(2 * kNsPerSecond);  // disabled: no timeout
  EXPECT_FALSE(re.drive.command_timeout_at().has_value());
  re.drive.enable(2 * kNsPerSecond);
  re.drive.read(2 * kNsPerSecond + 20 * kMs);  // enabled now
  re.drive.read(2 * kNsPerSecond + 169 * kMs);
  EXPECT_EQ(re.drive.state(), DriveState::kEnabled);
  // At rest already: the timeout's quick stop holds it there, latched.
  const DriveFeedback fb = re.drive.read(2 * kNsPerSecond + 171 * kMs);
  EXPECT_EQ(fb.state, DriveState::kQuickStop);
  EXPECT_EQ(fb.fault_code, kFaultCommandTimeout);
  EXPECT_EQ(*re.drive.command_timeout_at(), 2 * kNsPerSecond + 170 * kMs);
}

TEST(SimDrive, CommandTimeoutFollowsTheCranesPeriod) {
  // Another crane (a 10 Hz loop): default 3 T = 0.3 s, bounds [0.2, 2.0] s.
  CraneParams slow = test::paper_crane();
  slow.period_s = 0.1;
  auto world = test::make_world(kMovingWorld, slow);
  world->start(0);
  SimDrive d(world);
  configure(d, "{}");
  EXPECT_DOUBLE_EQ(d.config().command_timeout_s, 0.3);
  EXPECT_THROW(configure(d, "command_timeout_s: 0.15"), config::ConfigError);
  EXPECT_THROW(configure(d, "command_timeout_s: 2.5"), config::ConfigError);
  configure(d, "command_timeout_s: 2.0");
  ASSERT_TRUE(d.activate(0).ok);
  hold_force(d, 0.0, 0, 500 * kMs, 100 * kMs);
  d.read(2499 * kMs);
  EXPECT_EQ(d.state(), DriveState::kEnabled);
  d.read(2501 * kMs);
  EXPECT_EQ(d.state(), DriveState::kQuickStop);
  // The struct interface checks it too.
  SimDriveConfig c;
  c.command_timeout_s = 0.0;
  EXPECT_THROW(d.configure(c), std::invalid_argument);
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
  // The stall timeout is tied to the crane's period (0.05 s): [0.1, 1.0] s,
  // and cannot be switched off.
  EXPECT_EQ(key_of("command_timeout_s: 0"), "command_timeout_s");
  EXPECT_EQ(key_of("command_timeout_s: -1"), "command_timeout_s");
  EXPECT_EQ(key_of("command_timeout_s: .nan"), "command_timeout_s");
  EXPECT_EQ(key_of("command_timeout_s: .inf"), "command_timeout_s");
  EXPECT_EQ(key_of("command_timeout_s: 0.09"), "command_timeout_s");
  EXPECT_EQ(key_of("command_timeout_s: 1.01"), "command_timeout_s");
  EXPECT_EQ(key_of("command_timeout_s: 0.1"), "(no error)");
  EXPECT_EQ(key_of("command_timeout_s: 1.0"), "(no error)");
  // Velocity mode needs the inverter's speed loop: the paper's crane gives
  // none (crane.drive), so the three keys are required here, each in range.
  EXPECT_EQ(key_of("mode: velocity"), "mode");
  const std::string loop = "mode: velocity\nspeed_lag_s: 0.05\naccel_limit_mps2: 0.4\n";
  EXPECT_EQ(key_of(loop), "jerk_limit_mps3");
  EXPECT_EQ(key_of(loop + "jerk_limit_mps3: 100"), "(no error)");
  EXPECT_EQ(key_of(loop + "jerk_limit_mps3: -1"), "jerk_limit_mps3");
  EXPECT_EQ(key_of("mode: velocity\nspeed_lag_s: 0\naccel_limit_mps2: 0.4\njerk_limit_mps3: 100"),
            "speed_lag_s");
}

}  // namespace
}  // namespace craned::drivers::sim
