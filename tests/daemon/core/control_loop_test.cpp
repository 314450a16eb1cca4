// The control loop on the simulated crane, stepped in simulated time: the
// paper's scenario end to end, and every fault path of the cycle (stale,
// invalid and implausible samples, a tripped drive, overruns), commands from
// the DDS queue, and the controlled stop on shutdown.
#include "craned/daemon/control_loop.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>

#include "craned/drivers/sim/drive.hpp"
#include "fault_matrix.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

using safety::Mode;
using testing::LoopRig;

bool at_rest_in(const CycleRecord& r, Mode m) {
  return r.mode == m && r.at_rest;
}

TEST(ControlLoop, PaperScenarioBrakesInFrontOfThePersonAndHolds) {
  LoopRig rig;
  ASSERT_TRUE(
      rig.step_until([](const CycleRecord& r) { return at_rest_in(r, Mode::kHolding); }, 400));
  const State& s = rig.truth();
  const double l = rig.config().crane.rope_length_m;
  const double front = s(kX) + l * std::sin(s(kTheta)) + 0.5 * 0.1 * 1.8;
  EXPECT_LT(front, 1.2) << "the expanded payload stops before the person's face";
  EXPECT_GT(s(kX), 0.5) << "and not absurdly early";
  bool braked = false;
  double max_swing = 0.0;
  for (const CycleRecord& r : rig.records()) {
    braked |= r.braking_started;
    max_swing = std::max(max_swing, std::abs(r.true_theta_rad));
    EXPECT_EQ(r.fault_flags, 0u) << "t=" << r.t_s;
  }
  EXPECT_TRUE(braked);
  EXPECT_LT(max_swing, rig.config().crane.theta_max_rad);
  EXPECT_TRUE(rig.has_event(dds::EventKind::kBrakeDecision));
  EXPECT_TRUE(rig.has_event(dds::EventKind::kModeChange));
  // The state records follow the cycles one to one.
  ASSERT_EQ(rig.states().size(), rig.records().size());
  EXPECT_EQ(rig.states().back().mode, dds::Mode::kHolding);
}

TEST(ControlLoop, TheRecordCarriesTheControllersAndTheEstimatesStatus) {
  LoopRig rig;
  ASSERT_TRUE(
      rig.step_until([](const CycleRecord& r) { return at_rest_in(r, Mode::kHolding); }, 400));
  ASSERT_EQ(rig.states().size(), rig.records().size());
  bool saw_braking = false;
  for (std::size_t i = 0; i < rig.records().size(); ++i) {
    const CycleRecord& r = rig.records()[i];
    const dds::StateRecord& s = rig.states()[i];
    EXPECT_TRUE(r.estimate_valid) << "t=" << r.t_s;
    EXPECT_TRUE(r.controller_ok) << "t=" << r.t_s;
    EXPECT_TRUE(r.in_envelope) << "t=" << r.t_s;
    EXPECT_EQ(r.stamp_ns, static_cast<std::uint64_t>(i) * rig.period_ns());
    // The DDS sample is the record's dds fields.
    EXPECT_EQ(s.stamp_ns, r.stamp_ns);
    EXPECT_EQ(s.estimate_valid, r.estimate_valid);
    EXPECT_EQ(s.controller_ok, r.controller_ok);
    EXPECT_EQ(s.in_envelope, r.in_envelope);
    EXPECT_EQ(s.predicted_reach_m, r.predicted_reach_m);
    EXPECT_EQ(s.solve_us, r.solve_us);
    EXPECT_EQ(s.plus_x_obstacle_present, r.plus_x_obstacle_present);
    EXPECT_EQ(s.plus_x_obstacle_distance_m, r.plus_x_obstacle_distance_m);
    EXPECT_EQ(s.minus_x_covered, r.minus_x_covered);
    EXPECT_EQ(s.obstacle_side, r.obstacle_side);
    if (r.mode == Mode::kBraking) {
      saw_braking = true;
      EXPECT_EQ(r.actuation, static_cast<std::uint32_t>(safety::Actuation::kBraking));
      EXPECT_EQ(r.brake_reason, static_cast<std::uint32_t>(safety::BrakeReason::kObstacle));
      EXPECT_GT(r.qp_iterations, 0u) << "the braking MPC solved a QP";
    }
  }
  EXPECT_TRUE(saw_braking);
}

TEST(ControlLoop, TheObserversSwingRateFollowsTheTruth) {
  LoopRig rig;
  rig.step_until([](const CycleRecord& r) { return r.t_s > 6.0; }, 200);
  double worst = 0.0;
  for (const CycleRecord& r : rig.records()) {
    if (r.t_s < 0.5) continue;
    worst = std::max(worst, std::abs(r.theta_dot_radps - r.true_theta_dot_radps));
  }
  EXPECT_LT(worst, 5e-3);  // swing rates reach ~0.05 rad/s here
}

/// Steps until moving at some speed, then applies `fault` and expects FAULT
/// with `flag`, a controlled stop of the crane, and a FAULT event.
void expect_fault_stop(LoopRig& rig, const std::function<void()>& fault, std::uint32_t flag,
                       bool drive_controllable = true) {
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  fault();
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kFault; }, 20));
  EXPECT_NE(rig.records().back().fault_flags & flag, 0u) << rig.records().back().fault_flags;
  EXPECT_TRUE(rig.has_event(dds::EventKind::kFault));
  // The crane comes to rest (braking controller, or the drive's own ramp).
  for (int i = 0; i < 400 && std::abs(rig.truth()(kV)) > 2e-3; ++i) rig.step();
  EXPECT_LT(std::abs(rig.truth()(kV)), 2e-3);
  EXPECT_EQ(rig.loop().mode(), Mode::kFault) << "a fault stays latched";
  if (drive_controllable) {
    EXPECT_EQ(rig.drive().state(), drivers::DriveState::kEnabled);
  }
}

TEST(ControlLoop, AStaleEncoderTripsAfterMaxStaleCyclesAndBrakes) {
  LoopRig rig;
  const int limit = rig.config().loop.staleness.swing_sensor.max_stale_cycles;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  rig.encoder().inject_fault(drivers::sim::SensorFault::kStale);
  for (int i = 1; i < limit; ++i) {
    rig.step();
    EXPECT_EQ(rig.records().back().fault_flags, 0u) << "cycle " << i << " is still tolerated";
  }
  rig.step();
  EXPECT_NE(rig.records().back().fault_flags & kFaultSwingStale, 0u);
  EXPECT_EQ(rig.records().back().mode, Mode::kFault);
  record_fault_row("swing encoder stale (late or repeated samples)",
                   "loop.staleness.swing_sensor.max_stale_cycles stale samples in a row",
                   "braking MPC", "FAULT until RESET at rest",
                   "ControlLoop.AStaleEncoderTripsAfterMaxStaleCyclesAndBrakes");
}

TEST(ControlLoop, InvalidEncoderSamplesFault) {
  LoopRig rig;
  // The swing estimate then gets too old: the drive's quick stop (never a
  // controller on an invalid state), not the braking controller.
  expect_fault_stop(
      rig, [&] { rig.encoder().inject_fault(drivers::sim::SensorFault::kInvalid); },
      kFaultSwingStale, /*drive_controllable=*/false);
  record_fault_row("swing encoder invalid samples", "invalid samples are stale: the stream trips",
                   "braking MPC, the drive's quick stop once the estimate is too old",
                   "FAULT until RESET at rest, trolley stopped",
                   "ControlLoop.InvalidEncoderSamplesFault");
}

TEST(ControlLoop, AStaleLidarFaults) {
  LoopRig rig([](YAML::Node& root) {  // the only scanner (two: tests/.../perception_loop_test.cpp)
    YAML::Node one(YAML::NodeType::Sequence);
    one.push_back(root["drivers"]["range_scanners"][0]);
    root["drivers"]["range_scanners"] = one;
  });
  expect_fault_stop(
      rig, [&] { rig.lidar().inject_fault(drivers::sim::SensorFault::kStale); },
      kFaultScannerStale);
  record_fault_row("every range scanner stale or blind (the only one here)",
                   "loop.staleness.range_scanner.max_stale_cycles stale or degraded scans",
                   "braking MPC (state valid, drive controllable)",
                   "FAULT until RESET at rest, drive enabled holding",
                   "ControlLoop.AStaleLidarFaults");
}

TEST(ControlLoop, ATrippedDriveFaultsAndIsNoLongerCommanded) {
  // A tripped drive has its power stage off: the trolley coasts (the sim has
  // no mechanical brake), the loop can only stop commanding it.
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  rig.drive().inject_fault(rig.now(), drivers::sim::kFaultOverspeed);
  rig.step();
  EXPECT_NE(rig.records().back().fault_flags & kFaultDriveState, 0u);
  EXPECT_EQ(rig.records().back().mode, Mode::kFault);
  for (int i = 0; i < 20; ++i) {
    rig.step();
    EXPECT_EQ(rig.records().back().force_n, 0.0);
    EXPECT_EQ(rig.records().back().mode, Mode::kFault);
  }
  EXPECT_TRUE(rig.has_event(dds::EventKind::kFault));
  record_fault_row("drive fault (tripped)", "DriveFeedback.state = fault",
                   "no more commands (the drive's power stage is off)",
                   "FAULT until RESET at rest (re-arms the drive)",
                   "ControlLoop.ATrippedDriveFaultsAndIsNoLongerCommanded");
}

TEST(ControlLoop, LostDriveFeedbackQuickStopsTheDrive) {
  // Forwards to the drive but freezes its feedback once armed.
  struct FrozenFeedback final : drivers::TrolleyDrive {
    explicit FrozenFeedback(drivers::DriverPtr<drivers::TrolleyDrive> d) : inner(std::move(d)) {}
    void configure(const drivers::DriverParameters& p) override { inner->configure(p); }
    drivers::Result activate(TimeNs now) override { return inner->activate(now); }
    void deactivate(TimeNs now) override { inner->deactivate(now); }
    void enable(TimeNs now) override { inner->enable(now); }
    void disable(TimeNs now) override { inner->disable(now); }
    void quick_stop(TimeNs now) override {
      ++quick_stops;
      inner->quick_stop(now);
    }
    void fault_reset(TimeNs now) override { inner->fault_reset(now); }
    void command_force(TimeNs now, double f) override { inner->command_force(now, f); }
    void command_velocity(TimeNs now, double v) override { inner->command_velocity(now, v); }
    drivers::DriveFeedback read(TimeNs now) override {
      const drivers::DriveFeedback fb = inner->read(now);
      if (!frozen) last = fb;
      return last;
    }
    drivers::DriverPtr<drivers::TrolleyDrive> inner;
    drivers::DriveFeedback last;
    bool frozen = false;
    int quick_stops = 0;
  };
  LoopRig rig;
  auto* sim = &rig.drive();
  auto* wrapper = new FrozenFeedback(std::move(rig.system().trolley_drive));
  rig.system().trolley_drive =
      drivers::adopt_driver(std::unique_ptr<drivers::TrolleyDrive>(wrapper));
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  wrapper->frozen = true;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kFault; }, 10));
  EXPECT_NE(rig.records().back().fault_flags & kFaultDriveStale, 0u);
  EXPECT_EQ(wrapper->quick_stops, 1);
  for (int i = 0; i < 100; ++i) rig.step();
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.01) << "the drive's own ramp stopped the trolley";
  EXPECT_NE(sim->state(), drivers::DriveState::kEnabled);
  record_fault_row("drive feedback lost (repeated samples)",
                   "loop.staleness.trolley_drive.max_stale_cycles stale samples",
                   "drive quick stop", "FAULT until RESET at rest, trolley stopped",
                   "ControlLoop.LostDriveFeedbackQuickStopsTheDrive");
}

/// Forwards to the real encoder, but reports `theta_rad` once armed.
class ImplausibleEncoder final : public drivers::SwingAngleSensor {
 public:
  explicit ImplausibleEncoder(drivers::DriverPtr<drivers::SwingAngleSensor> inner)
      : inner_(std::move(inner)) {}
  void configure(const drivers::DriverParameters& p) override { inner_->configure(p); }
  drivers::Result activate(TimeNs now) override { return inner_->activate(now); }
  void deactivate(TimeNs now) override { inner_->deactivate(now); }
  drivers::SwingSample read(TimeNs now) override {
    drivers::SwingSample s = inner_->read(now);
    if (armed) s.theta_rad = theta_rad;
    return s;
  }
  bool armed = false;
  double theta_rad = 0.0;

 private:
  drivers::DriverPtr<drivers::SwingAngleSensor> inner_;
};

TEST(ControlLoop, AnImplausibleSwingAngleFaultsAtOnce) {
  LoopRig rig;
  auto* wrapper = new ImplausibleEncoder(std::move(rig.system().swing_sensor));
  rig.system().swing_sensor =
      drivers::adopt_driver(std::unique_ptr<drivers::SwingAngleSensor>(wrapper));
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  wrapper->armed = true;
  wrapper->theta_rad = 0.5;  // beyond max_swing_rad
  rig.step();
  EXPECT_NE(rig.records().back().fault_flags & kFaultSwingImplausible, 0u);
  EXPECT_EQ(rig.records().back().mode, Mode::kFault);
  // The implausible value was not used by the estimate.
  EXPECT_LT(std::abs(rig.records().back().theta_rad), 0.05);
  record_fault_row("swing angle implausible (|theta| > max_swing_rad)",
                   "loop.plausibility.max_swing_rad, at once",
                   "the sample is not used; braking MPC", "FAULT until RESET at rest",
                   "ControlLoop.AnImplausibleSwingAngleFaultsAtOnce");
}

TEST(ControlLoop, AJumpOfTheSwingAngleIsImplausible) {
  LoopRig rig;
  auto* wrapper = new ImplausibleEncoder(std::move(rig.system().swing_sensor));
  rig.system().swing_sensor =
      drivers::adopt_driver(std::unique_ptr<drivers::SwingAngleSensor>(wrapper));
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.05; }, 200));
  wrapper->armed = true;
  wrapper->theta_rad = rig.records().back().theta_measured_rad + 0.1;  // below max, but a jump
  rig.step();
  EXPECT_NE(rig.records().back().fault_flags & kFaultSwingImplausible, 0u);
  record_fault_row("swing angle jump", "loop.plausibility.max_swing_step_rad, at once",
                   "the sample is not used; braking MPC", "FAULT until RESET at rest",
                   "ControlLoop.AJumpOfTheSwingAngleIsImplausible");
}

/// A clock whose cycles take `cycle_ns` from the `slow_from`-th wake-up on.
class SlowClock final : public LoopClock {
 public:
  TimeNs now() override { return now_; }
  void sleep_until(TimeNs deadline) override {
    if (deadline > now_) now_ = deadline;
    ++wakeups;
    if (wakeups >= slow_from) now_ += cycle_ns;  // the coming cycle takes this long
  }
  bool is_real_time() const override { return true; }
  TimeNs now_ = 0;
  int wakeups = 0;
  int slow_from = 1'000'000;
  TimeNs cycle_ns = 0;
};

TEST(ControlLoop, OverrunsInARowFaultWithAControlledStopAndAreResynced) {
  LoopRig rig;
  SlowClock clock;
  clock.slow_from = 100;                     // moving by then
  clock.cycle_ns = rig.period_ns() * 3 / 2;  // every cycle from then on overruns
  rig.loop().run(clock, 0, 130);
  rig.drain();
  const LoopCounters& n = rig.loop().counters();
  EXPECT_GE(n.overruns, 3u);
  // Re-synchronised: each overrun skips exactly one release (1.5 periods
  // late), no burst of catch-up cycles.
  EXPECT_EQ(n.skipped_releases, n.overruns);
  bool faulted = false;
  for (const CycleRecord& r : rig.records()) {
    if (r.fault_flags & kFaultOverruns) faulted = true;
  }
  EXPECT_TRUE(faulted);
  EXPECT_TRUE(rig.has_event(dds::EventKind::kOverrun));
  // The fault braked the crane; at shutdown the drive was disabled.
  EXPECT_TRUE(rig.loop().drive_disabled());
  record_fault_row("control cycle overruns", "loop.overrun_fault_count overruns in a row",
                   "braking MPC; each overrun re-synchronised on the period grid",
                   "FAULT until RESET at rest",
                   "ControlLoop.OverrunsInARowFaultWithAControlledStopAndAreResynced");
}

TEST(ControlLoop, AFewOverrunsAreCountedButDoNotFault) {
  LoopRig rig;
  SlowClock clock;
  clock.slow_from = 50;
  clock.cycle_ns = rig.period_ns() + 1;
  // Two slow cycles, then back to normal: slow_from moves out of reach.
  struct Two : LoopClock {
    SlowClock& c;
    explicit Two(SlowClock& s) : c(s) {}
    TimeNs now() override { return c.now(); }
    void sleep_until(TimeNs d) override {
      c.sleep_until(d);
      if (c.wakeups == 51) c.slow_from = 1'000'000;  // wake-ups 50 and 51 were slow
    }
    bool is_real_time() const override { return true; }
  } two(clock);
  rig.loop().run(two, 0, 80);
  rig.drain();
  EXPECT_EQ(rig.loop().counters().overruns, 2u);
  for (const CycleRecord& r : rig.records()) EXPECT_EQ(r.fault_flags & kFaultOverruns, 0u);
}

TEST(ControlLoop, RunInSimulatedTimeKeepsTheGridAndHasNoOverruns) {
  LoopRig rig;
  SimulatedClock clock(0);
  rig.loop().run(clock, 0, 100);
  rig.drain();
  EXPECT_EQ(rig.loop().counters().overruns, 0u);
  ASSERT_GE(rig.records().size(), 100u);
  for (std::size_t i = 0; i < rig.records().size(); ++i) {
    EXPECT_NEAR(rig.records()[i].t_s, 0.05 * static_cast<double>(i), 1e-9);
    EXPECT_EQ(rig.records()[i].latency_us, 0.0);
  }
}

TEST(ControlLoop, ShutdownWhileMovingBrakesToRestThenDisablesTheDrive) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  rig.loop().request_shutdown();
  bool running = true;
  int cycles = 0;
  while (running && cycles < 400) {
    running = rig.step();
    ++cycles;
  }
  EXPECT_FALSE(running);
  EXPECT_LT(std::abs(rig.truth()(kV)), 5e-3) << "at rest before the drive is disabled";
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kDisabled);
  EXPECT_TRUE(rig.loop().drive_disabled());
  bool braked = false;
  for (const CycleRecord& r : rig.records()) braked |= r.mode == Mode::kBraking;
  EXPECT_TRUE(braked) << "stopped with the braking controller, not by cutting power";
}

TEST(ControlLoop, ShutdownWhenIdleDisablesAtOnce) {
  LoopRig rig(testing::armed_without_goto);
  rig.step();
  rig.loop().request_shutdown();
  EXPECT_FALSE(rig.step());
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kDisabled);
}

dds::CommandRecord command(dds::CommandKind kind, std::uint32_t seq, double target = 0.0) {
  dds::CommandRecord c;
  c.kind = kind;
  c.sequence = seq;
  c.target_m = target;
  dds::set_text(c.sender, "operator-7");
  return c;
}

TEST(ControlLoop, CommandsFromTheQueueDriveTheSupervisor) {
  LoopRig rig(testing::armed_without_goto);
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 1, 0.5)));
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kMoving);
  EXPECT_DOUBLE_EQ(rig.records().back().target_m, 0.5);
  // RESUME does not apply while moving: refused, answered with the sender.
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kResume, 2)));
  rig.step();
  int refused = 0, applied = 0;
  for (const dds::EventRecord& e : rig.events()) {
    if (e.kind == dds::EventKind::kCommandApplied) {
      ++applied;
      EXPECT_EQ(e.command_sequence, 1u);  // the GOTO
      EXPECT_STREQ(e.reason, "GOTO target_m = 0.5 m applied");
      EXPECT_EQ(e.mode_from, dds::Mode::kIdle);
      EXPECT_EQ(e.mode_to, dds::Mode::kMoving);
    }
    if (e.kind != dds::EventKind::kCommandRefused) continue;
    ++refused;
    EXPECT_EQ(e.command_sequence, 2u);
    EXPECT_STREQ(e.command_sender, "operator-7");
    EXPECT_THAT(e.reason, ::testing::HasSubstr("RESUME refused: does not apply in mode MOVING"));
  }
  EXPECT_EQ(refused, 1);
  EXPECT_EQ(applied, 1);
  // STOP comes through its own queue, before the commands.
  ASSERT_TRUE(rig.channels().stops.try_push(command(dds::CommandKind::kStop, 3)));
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kBraking);
  EXPECT_EQ(rig.loop().counters().commands, 3u);
  int stop_verdicts = 0;
  for (const dds::EventRecord& e : rig.events()) {
    stop_verdicts += e.kind == dds::EventKind::kCommandApplied && e.command_sequence == 3;
  }
  EXPECT_EQ(stop_verdicts, 1);
}

TEST(ControlLoop, EveryCommandTakenGetsExactlyOneVerdict) {
  LoopRig rig(testing::armed_without_goto);
  rig.step();
  // Two GOTOs in one cycle: the later one acts, the earlier is superseded.
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 10, 0.4)));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 11, 0.6)));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kReset, 12)));
  rig.step();
  std::map<std::uint32_t, int> verdicts;
  for (const dds::EventRecord& e : rig.events()) {
    if (e.kind != dds::EventKind::kCommandApplied && e.kind != dds::EventKind::kCommandRefused)
      continue;
    verdicts[e.command_sequence]++;
    if (e.command_sequence == 10) {
      EXPECT_EQ(e.kind, dds::EventKind::kCommandRefused);
      EXPECT_THAT(e.reason, ::testing::HasSubstr("superseded by GOTO #11 from operator-7"));
    }
    if (e.command_sequence == 11) {
      EXPECT_EQ(e.kind, dds::EventKind::kCommandApplied);
    }
    if (e.command_sequence == 12) {
      EXPECT_EQ(e.kind, dds::EventKind::kCommandRefused);  // nothing to reset in IDLE
    }
  }
  EXPECT_EQ(verdicts.size(), 3u);
  for (const auto& [seq, n] : verdicts) EXPECT_EQ(n, 1) << "#" << seq;
  EXPECT_DOUBLE_EQ(rig.records().back().target_m, 0.6);
}

TEST(ControlLoop, ACommandOfAnUnknownKindIsAnsweredAndNeverIndexedWith) {
  // The validator lets no such record through; the loop must still not
  // index its table with a value from another thread.
  LoopRig rig(testing::armed_without_goto);
  rig.step();
  for (const int kind : {7, 200, 255}) {
    dds::CommandRecord c = command(dds::CommandKind::kGoto, 10 + kind, 0.5);
    c.kind = static_cast<dds::CommandKind>(kind);
    ASSERT_TRUE(rig.channels().commands.try_push(c));
  }
  rig.step();
  int answered = 0;
  for (const dds::EventRecord& e : rig.events()) {
    if (e.kind != dds::EventKind::kCommandRejected) continue;
    ++answered;
    EXPECT_STREQ(e.command_sender, "operator-7");
    EXPECT_THAT(e.reason, ::testing::HasSubstr("unknown command kind"));
    EXPECT_TRUE(e.value == 7.0 || e.value == 200.0 || e.value == 255.0) << e.value;
  }
  EXPECT_EQ(answered, 3);
  EXPECT_EQ(rig.loop().counters().commands_invalid, 3u);
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle) << "none of them did anything";
  // A valid command afterwards still works.
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 20, 0.5)));
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kMoving);
}

/// Moving towards the person, the loop is not called for `gap_s` (the
/// thread stalled), then runs again: the estimate is re-initialised from the
/// fresh samples, never NaN.
void expect_finite_after_a_stall(double gap_s) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  rig.skip(drivers::from_seconds(gap_s));
  for (int i = 0; i < 100; ++i) {
    rig.step();
    const CycleRecord& r = rig.records().back();
    ASSERT_TRUE(std::isfinite(r.x_m) && std::isfinite(r.v_mps) && std::isfinite(r.theta_rad) &&
                std::isfinite(r.theta_dot_radps))
        << "cycle " << i << " after a " << gap_s << " s stall";
    ASSERT_TRUE(std::isfinite(r.force_n));
  }
  EXPECT_GE(rig.loop().estimator().reinitialisations(), 1u);
  EXPECT_TRUE(rig.loop().estimator().valid());
  // Re-initialised from the samples: it follows the truth again.
  const CycleRecord& r = rig.records().back();
  EXPECT_NEAR(r.theta_rad, r.true_theta_rad, 2e-3);
  EXPECT_NEAR(r.x_m, r.true_x_m, 5e-3);
}

TEST(ControlLoop, AStallOf1point1sLeavesAFiniteEstimate) {
  expect_finite_after_a_stall(1.1);
}

TEST(ControlLoop, AStallOf5sLeavesAFiniteEstimate) {
  expect_finite_after_a_stall(5.0);
}

TEST(ControlLoop, ResetAfterADriveTripReArmsTheDriveAtRest) {
  LoopRig rig(testing::armed_without_goto);
  rig.step();
  rig.drive().inject_fault(rig.now(), drivers::sim::kFaultOverspeed);
  rig.step();
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kReset, 1)));
  rig.step();
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.fault_flags == 0; }, 10))
      << "fault flags " << rig.records().back().fault_flags << ", drive "
      << drivers::to_string(rig.drive().state());
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kReset, 2)));
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kEnabled);
  EXPECT_TRUE(rig.has_event(dds::EventKind::kFaultInputsClear));
}

// ---------------------------------------------------------------- delays
// The hardware path in simulation: the drive applies each force 20 ms after
// the command (solve, bus, the drive's dead time), its feedback is 5 ms old
// when read and the encoder's samples 10 ms. The braking MPC rides the swing
// limit, so a controller that plans from the sampled state and ignores the
// dead time overshoots it; with loop.delay_compensation it must not.
struct DelayedRun {
  double true_max_swing_rad = 0.0;  // every world tick, not only the cycles
  double stop_x_m = 0.0;
  double front_m = 0.0;  // the expanded payload's front edge at rest
  bool braked = false;
  bool held = false;
  double lead_ms = 0.0;
  double drive_age_ms = 0.0;
  double swing_age_ms = 0.0;
};

DelayedRun run_paper_scenario(double command_delay_s, bool compensate) {
  LoopRig rig([&](YAML::Node& root) {
    YAML::Node d = root["drivers"];
    d["trolley_drive"]["parameters"]["command_delay_s"] = command_delay_s;
    d["trolley_drive"]["parameters"]["feedback_latency_s"] = 0.005;
    d["swing_sensor"]["parameters"]["latency_s"] = 0.01;
    root["loop"]["staleness"]["trolley_drive"]["max_age_s"] = 0.02;
    root["loop"]["delay_compensation"]["enabled"] = compensate;
    root["loop"]["delay_compensation"]["actuation_delay_s"] = command_delay_s;
  });
  DelayedRun run;
  const TimeNs tick = drivers::from_seconds(rig.system().world->tick_s());
  for (int i = 0; i < 400 && !run.held; ++i) {
    const TimeNs t_cycle = rig.now();
    rig.step();
    const CycleRecord& r = rig.records().back();
    for (TimeNs t = t_cycle - rig.period_ns() + tick; t <= t_cycle; t += tick) {
      run.true_max_swing_rad =
          std::max(run.true_max_swing_rad, std::abs(rig.system().world->state_at(t)(kTheta)));
    }
    run.braked |= r.braking_started;
    run.held = at_rest_in(r, Mode::kHolding);
    EXPECT_EQ(r.fault_flags, 0u) << "t=" << r.t_s;
    run.lead_ms = r.lead_ms;
    run.drive_age_ms = std::max(run.drive_age_ms, r.drive_age_ms);
    run.swing_age_ms = std::max(run.swing_age_ms, r.swing_age_ms);
  }
  const State& s = rig.truth();
  run.stop_x_m = s(kX);
  run.front_m = s(kX) + rig.config().crane.rope_length_m * std::sin(s(kTheta)) + 0.5 * 0.1 * 1.8;
  return run;
}

TEST(DelayCompensation, KeepsTheSwingLimitAndTheStopWithDelayedIoLikeWithoutDelays) {
  const DelayedRun ideal = run_paper_scenario(0.0, true);
  const DelayedRun delayed = run_paper_scenario(0.02, true);
  ASSERT_TRUE(ideal.held && delayed.held);
  EXPECT_TRUE(delayed.braked);
  EXPECT_LT(delayed.front_m, 1.2);
  EXPECT_LT(delayed.true_max_swing_rad, 0.0202) << "theta_max 0.02 rad, between the cycles too";
  EXPECT_NEAR(delayed.true_max_swing_rad, ideal.true_max_swing_rad, 5e-4);
  EXPECT_NEAR(delayed.stop_x_m, ideal.stop_x_m, 0.005);
  // The loop saw the delays it compensated.
  EXPECT_NEAR(delayed.lead_ms, 20.0, 1e-6);
  EXPECT_NEAR(delayed.drive_age_ms, 5.0, 1.0 + 1e-6);    // 1 ms feedback period
  EXPECT_NEAR(delayed.swing_age_ms, 10.0, 10.0 + 1e-6);  // 10 ms encoder period
  EXPECT_GE(delayed.swing_age_ms, 10.0 - 1e-6);
  std::printf("true max swing: ideal %.6f, delayed+compensated %.6f rad; stop %.4f / %.4f m\n",
              ideal.true_max_swing_rad, delayed.true_max_swing_rad, ideal.stop_x_m,
              delayed.stop_x_m);
}

TEST(DelayCompensation, WithoutItTheSameDelaysOvershootTheSwingLimit) {
  // The control for the test above: proves the delays are large enough to matter.
  const DelayedRun uncompensated = run_paper_scenario(0.02, false);
  ASSERT_TRUE(uncompensated.held);
  EXPECT_GT(uncompensated.true_max_swing_rad, 0.0215);
  EXPECT_EQ(uncompensated.lead_ms, 0.0);
  std::printf("true max swing uncompensated: %.6f rad, stop %.4f m\n",
              uncompensated.true_max_swing_rad, uncompensated.stop_x_m);
}

TEST(DelayCompensation, ADriveThatAppliesForcesLateShowsIt) {
  LoopRig rig([](YAML::Node& root) {
    root["drivers"]["trolley_drive"]["parameters"]["command_delay_s"] = 0.02;
  });
  rig.drive().command_force(rig.now(), 5.0);
  rig.system().world->advance_to(rig.now() + 19'000'000);
  EXPECT_EQ(rig.system().world->actuator().force_n, 0.0) << "still in flight at 19 ms";
  rig.system().world->advance_to(rig.now() + 21'000'000);
  EXPECT_EQ(rig.system().world->actuator().force_n, 5.0) << "acting from 20 ms";
  // A quick stop acts at once and drops what is in flight.
  rig.drive().command_force(rig.now() + 21'000'000, -5.0);
  rig.drive().quick_stop(rig.now() + 22'000'000);
  EXPECT_EQ(rig.system().world->actuator().pending(), 0);
}

// ---------------------------------------------------------------- stale scans
// The person stands still. Whatever the ages of the scans and of the drive's
// feedback, the tracked obstacle must not seem to move: a scan older than
// the drive's sample (placed with the trolley's x at the scan's stamp) must
// not make it recede and shrink the zone, and an old drive sample (carried to
// the cycle's time) must not make it approach.
struct TrackedRun {
  double min_obstacle_v = 0.0, max_obstacle_v = 0.0;  // while braking and moving
  bool braked = false;
  double front_m = 0.0;
};

TrackedRun run_with_ages(double scan_latency_s, double drive_latency_s) {
  LoopRig rig([&](YAML::Node& root) {
    testing::make_ideal_sensors(root);
    for (YAML::Node scanner : root["drivers"]["range_scanners"]) {
      scanner["parameters"]["latency_s"] = scan_latency_s;
    }
    root["drivers"]["trolley_drive"]["parameters"]["feedback_latency_s"] = drive_latency_s;
    root["loop"]["staleness"]["trolley_drive"]["max_age_s"] = drive_latency_s + 0.01;
    root["loop"]["staleness"]["range_scanner"]["max_age_s"] = scan_latency_s + 0.06;
    root["loop"]["staleness"]["range_scanner"]["max_stale_cycles"] = 5;  // the first scan is late
    root["safe_distance"]["sensor_latency_s"] = scan_latency_s;
  });
  TrackedRun run;
  for (int i = 0; i < 400; ++i) {
    rig.step();
    const CycleRecord& r = rig.records().back();
    EXPECT_EQ(r.fault_flags, 0u) << "t=" << r.t_s;
    run.braked |= r.braking_started;
    if (r.obstacle_present && std::abs(r.v_mps) > 0.01) {
      run.min_obstacle_v = std::min(run.min_obstacle_v, r.obstacle_velocity_mps);
      run.max_obstacle_v = std::max(run.max_obstacle_v, r.obstacle_velocity_mps);
    }
    if (at_rest_in(r, Mode::kHolding)) break;
  }
  const State& s = rig.truth();
  run.front_m = s(kX) + rig.config().crane.rope_length_m * std::sin(s(kTheta)) + 0.5 * 0.1 * 1.8;
  return run;
}

TEST(ControlLoop, AStandingPersonDoesNotSeemToMoveWhateverTheSamplesAges) {
  struct Case {
    double scan_latency_s, drive_latency_s;
  };
  for (const Case c : {Case{0.0, 0.0}, Case{0.12, 0.0}, Case{0.0, 0.04}, Case{0.12, 0.04}}) {
    const TrackedRun r = run_with_ages(c.scan_latency_s, c.drive_latency_s);
    std::printf("scan %.2f s, drive %.2f s: obstacle velocity [%+.5f, %+.5f] m/s, front %.4f m\n",
                c.scan_latency_s, c.drive_latency_s, r.min_obstacle_v, r.max_obstacle_v, r.front_m);
    EXPECT_TRUE(r.braked);
    EXPECT_LT(r.front_m, 1.2);
    EXPECT_GT(r.min_obstacle_v, -0.001) << "scan " << c.scan_latency_s << " s, drive "
                                        << c.drive_latency_s << " s: seems to approach";
    EXPECT_LT(r.max_obstacle_v, 0.001) << "scan " << c.scan_latency_s << " s, drive "
                                       << c.drive_latency_s << " s: seems to recede";
  }
}

}  // namespace
}  // namespace craned::daemon
