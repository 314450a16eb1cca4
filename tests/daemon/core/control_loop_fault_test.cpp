// The fail-safe loop (issue 9, the loop's side), on the simulated crane in
// simulated time: a latched start, never a controller on an invalid state
// (the drive's own quick stop instead), the drive's own stop codes, ESTOP as
// IEC 60204-1 stop category 1, the shutdown's quick stop, stalls of the
// control thread while moving towards the person, and the loop's exact
// refusal reasons (issue 12).
//
// Each test that shows a row of the fault matrix (docs/safety.md) writes it
// with record_fault_row() (tests/daemon/core/fault_matrix.hpp).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <string>

#include "craned/daemon/control_loop.hpp"
#include "craned/drivers/sim/drive.hpp"
#include "fault_matrix.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

using safety::Mode;
using ::testing::HasSubstr;
using testing::LoopRig;

dds::CommandRecord command(dds::CommandKind kind, std::uint32_t seq, double target = 0.0) {
  dds::CommandRecord c;
  c.kind = kind;
  c.sequence = seq;
  c.target_m = target;
  rt::set_text(c.sender, "operator-7");
  return c;
}

/// The verdict of the command with `seq` (the last one, if several).
const dds::EventRecord* verdict(const LoopRig& rig, std::uint32_t seq) {
  const dds::EventRecord* found = nullptr;
  for (const dds::EventRecord& e : rig.events()) {
    if ((e.kind == dds::EventKind::kCommandApplied || e.kind == dds::EventKind::kCommandRefused) &&
        e.command_sequence == seq) {
      found = &e;
    }
  }
  return found;
}

void send(LoopRig& rig, dds::CommandKind kind, std::uint32_t seq, double target = 0.0) {
  const dds::CommandRecord c = command(kind, seq, target);
  const bool stop = kind == dds::CommandKind::kStop || kind == dds::CommandKind::kEstop;
  ASSERT_TRUE(stop ? rig.channels().stops.try_push(c) : rig.channels().commands.try_push(c));
}

/// The paper's person: the expanded payload's front edge must stay before
/// its face at every world tick kept (config/craned.yaml).
constexpr double kPersonFaceM = 1.2;
double payload_front(LoopRig& rig, const State& s) {
  const auto& sd = rig.config().safety.safe_distance;
  return s(kX) + rig.config().crane.rope_length_m * std::sin(s(kTheta)) +
         0.5 * sd.payload_width_m * (1.0 + sd.expansion_k);
}

/// Steps `cycles`, tracking the largest front edge over every world tick.
double step_tracking_front(LoopRig& rig, int cycles) {
  double front = payload_front(rig, rig.truth());
  const TimeNs tick = drivers::from_seconds(rig.system().world->tick_s());
  for (int i = 0; i < cycles; ++i) {
    const TimeNs from = rig.now() - rig.period_ns();
    rig.step();
    for (TimeNs t = std::max<TimeNs>(from, 0) + tick; t <= rig.now() - rig.period_ns(); t += tick) {
      front = std::max(front, payload_front(rig, rig.system().world->state_at(t)));
    }
  }
  return front;
}

// ------------------------------------------------------------- latched start

TEST(FailSafeLoop, StartsLatchedInFaultAndMovesOnlyAfterAReset) {
  LoopRig rig([](YAML::Node& root) { root.remove("startup"); });
  EXPECT_EQ(rig.loop().mode(), Mode::kFault) << "before the first cycle";
  const double x0 = rig.truth()(kX);
  for (int i = 0; i < 20; ++i) rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);
  EXPECT_LT(std::abs(rig.truth()(kX) - x0), 1e-4) << "no motion while latched";
  EXPECT_LT(std::abs(rig.truth()(kV)), 1e-3);
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kEnabled) << "held at rest by the loop";
  for (const CycleRecord& r : rig.records()) EXPECT_EQ(r.fault_flags, 0u) << "t=" << r.t_s;

  send(rig, dds::CommandKind::kGoto, 1, 1.8);
  rig.step();
  ASSERT_NE(verdict(rig, 1), nullptr);
  EXPECT_EQ(verdict(rig, 1)->kind, dds::EventKind::kCommandRefused);
  EXPECT_THAT(verdict(rig, 1)->reason, HasSubstr("GOTO refused: latched in FAULT; RESET"));
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);

  send(rig, dds::CommandKind::kReset, 2);
  rig.step();
  ASSERT_NE(verdict(rig, 2), nullptr);
  EXPECT_EQ(verdict(rig, 2)->kind, dds::EventKind::kCommandApplied) << verdict(rig, 2)->reason;
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
  send(rig, dds::CommandKind::kGoto, 3, 1.8);
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kMoving);
  record_fault_row("restart (start-up)", "every start", "latched in FAULT, drive held at rest",
                   "FAULT until RESET at rest",
                   "FailSafeLoop.StartsLatchedInFaultAndMovesOnlyAfterAReset");
}

TEST(FailSafeLoop, ArmedStartIsIdle) {
  LoopRig rig(testing::armed_without_goto);
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
}

// ------------------------------------------------- never control on an invalid state

TEST(FailSafeLoop, ASilentEncoderEndsInTheDrivesQuickStopNeverAControllerOnAnOldState) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.2; }, 200));
  rig.encoder().inject_fault(drivers::sim::SensorFault::kStale);
  ASSERT_TRUE(rig.step_until(
      [](const CycleRecord& r) { return (r.fault_flags & kFaultEstimateInvalid) != 0; }, 20));
  const CycleRecord& invalid = rig.records().back();
  EXPECT_FALSE(invalid.estimate_valid);
  EXPECT_EQ(invalid.force_n, 0.0) << "no force from a controller on an invalid state";
  EXPECT_EQ(rig.loop().counters().drive_quick_stops, 1u);
  for (int i = 0; i < 100; ++i) {
    rig.step();
    EXPECT_EQ(rig.records().back().force_n, 0.0);
  }
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.01) << "the drive's own ramp stopped the trolley";
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);
  EXPECT_EQ(rig.loop().counters().drive_quick_stops, 1u) << "once";
  record_fault_row(
      "swing encoder silent (estimate too old)", "swing stream stale, then the estimate invalid",
      "drive quick stop", "FAULT latched, drive stopped",
      "FailSafeLoop.ASilentEncoderEndsInTheDrivesQuickStopNeverAControllerOnAnOldState");
}

/// Forwards to the real encoder, but reports `theta_rad` once armed (a
/// plausible value the controllers cannot handle).
class OffsetEncoder final : public drivers::SwingAngleSensor {
 public:
  explicit OffsetEncoder(drivers::DriverPtr<drivers::SwingAngleSensor> inner)
      : inner_(std::move(inner)) {}
  void configure(const drivers::DriverParameters& p) override { inner_->configure(p); }
  drivers::Result activate(TimeNs now) override { return inner_->activate(now); }
  void deactivate(TimeNs now) override { inner_->deactivate(now); }
  drivers::SwingSample read(TimeNs now) override {
    drivers::SwingSample s = inner_->read(now);
    s.theta_rad += offset_rad;
    return s;
  }
  double offset_rad = 0.0;

 private:
  drivers::DriverPtr<drivers::SwingAngleSensor> inner_;
};

TEST(FailSafeLoop, TheControllerFailingNCyclesInARowIsAFaultWithAQuickStop) {
  // The velocity model has no swing envelope, so only the controller's own
  // failure is left: an encoder whose offset grows by 0.04 rad a cycle (each
  // step plausible) to 0.3 rad, a swing no QP of the MPCs can bring back
  // inside its bound.
  LoopRig rig([](YAML::Node& root) {
    root["safe_distance"]["model"] = "velocity";
    root["loop"]["controller_fault_cycles"] = 2;
  });
  auto* encoder = new OffsetEncoder(std::move(rig.system().swing_sensor));
  rig.system().swing_sensor =
      drivers::adopt_driver(std::unique_ptr<drivers::SwingAngleSensor>(encoder));
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.2; }, 200));
  int failed_in_a_row = 0;
  for (int i = 0; i < 30 && (rig.records().back().fault_flags & kFaultController) == 0; ++i) {
    encoder->offset_rad = std::min(0.3, 0.04 * (i + 1));
    rig.step();
    const CycleRecord& r = rig.records().back();
    failed_in_a_row = r.controller_ok ? 0 : failed_in_a_row + 1;
    if ((r.fault_flags & kFaultController) == 0) {
      EXPECT_LT(failed_in_a_row, 2);
    }
  }
  ASSERT_NE(rig.records().back().fault_flags & kFaultController, 0u);
  EXPECT_EQ(failed_in_a_row, 2) << "the second failure in a row";
  EXPECT_EQ(rig.loop().counters().drive_quick_stops, 1u);
  double slowest = 1.0;
  for (int i = 0; i < 100; ++i) {
    rig.step();
    slowest = std::min(slowest, std::abs(rig.truth()(kV)));
  }
  EXPECT_LT(slowest, 0.01) << "the drive's own ramp stopped the trolley";
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);
  record_fault_row("controller failure",
                   "controller_ok false loop.controller_fault_cycles in a row", "drive quick stop",
                   "FAULT latched, drive stopped",
                   "FailSafeLoop.TheControllerFailingNCyclesInARowIsAFaultWithAQuickStop");
}

// ------------------------------------------------------- ESTOP, stop category 1

TEST(FailSafeLoop, EstopBrakesWithTheMpcThenDisablesTheDriveAtRestLatchedUntilReset) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.25; }, 200));
  send(rig, dds::CommandKind::kEstop, 1);
  rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kEstop);
  EXPECT_EQ(verdict(rig, 1)->kind, dds::EventKind::kCommandApplied);
  // The braking controller, not the quick stop: the state is valid.
  double max_swing = 0.0;
  bool disabled = false;
  for (int i = 0; i < 200 && !disabled; ++i) {
    rig.step();
    max_swing = std::max(max_swing, std::abs(rig.truth()(kTheta)));
    disabled = rig.drive().state() == drivers::DriveState::kDisabled;
    if (!disabled) {
      EXPECT_EQ(rig.drive().state(), drivers::DriveState::kEnabled);
    }
  }
  ASSERT_TRUE(disabled) << "the drive disabled at rest";
  EXPECT_TRUE(rig.records().back().at_rest);
  EXPECT_EQ(rig.loop().counters().drive_quick_stops, 0u);
  EXPECT_LT(max_swing, rig.config().crane.theta_max_rad * 1.05);
  for (int i = 0; i < 10; ++i) rig.step();
  EXPECT_EQ(rig.loop().mode(), Mode::kEstop) << "latched";
  EXPECT_EQ(rig.records().back().fault_flags, 0u) << "a drive disabled on purpose is no fault";
  send(rig, dds::CommandKind::kGoto, 2, 1.8);
  rig.step();
  EXPECT_THAT(verdict(rig, 2)->reason, HasSubstr("latched in ESTOP"));
  send(rig, dds::CommandKind::kReset, 3);
  rig.step();
  EXPECT_EQ(verdict(rig, 3)->kind, dds::EventKind::kCommandApplied) << verdict(rig, 3)->reason;
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
  rig.step();
  rig.step();
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kEnabled) << "RESET re-armed the drive";
  record_fault_row("ESTOP (operator)", "ESTOP command on craned/stop",
                   "braking MPC (stop category 1), drive disabled at rest",
                   "ESTOP until RESET at rest",
                   "FailSafeLoop.EstopBrakesWithTheMpcThenDisablesTheDriveAtRestLatchedUntilReset");
}

TEST(FailSafeLoop, EstopWithAnInvalidStateIsTheDrivesQuickStop) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.25; }, 200));
  rig.encoder().inject_fault(drivers::sim::SensorFault::kStale);
  send(rig, dds::CommandKind::kEstop, 1);
  ASSERT_TRUE(rig.step_until(
      [](const CycleRecord& r) { return (r.fault_flags & kFaultEstimateInvalid) != 0; }, 20));
  EXPECT_EQ(rig.loop().mode(), Mode::kEstop);
  EXPECT_EQ(rig.loop().counters().drive_quick_stops, 1u);
  for (int i = 0; i < 100; ++i) rig.step();
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.01);
  EXPECT_EQ(rig.loop().mode(), Mode::kEstop);
  send(rig, dds::CommandKind::kReset, 2);
  rig.step();
  EXPECT_EQ(verdict(rig, 2)->kind, dds::EventKind::kCommandRefused);
  EXPECT_THAT(verdict(rig, 2)->reason, HasSubstr("RESET refused"));
  record_fault_row("ESTOP with an invalid state", "ESTOP command; estimate invalid",
                   "the drive's quick stop (stop category 1 without a valid state)",
                   "ESTOP until RESET at rest",
                   "FailSafeLoop.EstopWithAnInvalidStateIsTheDrivesQuickStop");
}

// ----------------------------------------------------------------- RESET reasons

TEST(FailSafeLoop, ResetWhileTheFaultIsPresentNamesTheCause) {
  LoopRig rig([](YAML::Node& root) { root.remove("startup"); });
  rig.step();
  rig.fault_all_lidars(drivers::sim::SensorFault::kStale);
  for (int i = 0; i < 10; ++i) rig.step();
  send(rig, dds::CommandKind::kReset, 1);
  rig.step();
  ASSERT_NE(verdict(rig, 1), nullptr);
  EXPECT_EQ(verdict(rig, 1)->kind, dds::EventKind::kCommandRefused);
  EXPECT_STREQ(verdict(rig, 1)->reason,
               "RESET refused: the fault is still present: range scanner stale or blind");
}

TEST(FailSafeLoop, ResumeRefusedSaysHowLongTheCorridorHasBeenClear) {
  // Held in front of the person, who still stands there.
  LoopRig rig;
  ASSERT_TRUE(rig.step_until(
      [](const CycleRecord& r) { return r.mode == Mode::kHolding && r.at_rest; }, 400));
  send(rig, dds::CommandKind::kResume, 1);
  rig.step();
  ASSERT_NE(verdict(rig, 1), nullptr);
  EXPECT_EQ(verdict(rig, 1)->kind, dds::EventKind::kCommandRefused);
  EXPECT_STREQ(verdict(rig, 1)->reason, "RESUME refused: corridor clear for 0.00 s of 2.00 s");
}

TEST(FailSafeLoop, ResetWhileMovingSaysNotAtRest) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.25; }, 200));
  rig.fault_all_lidars(drivers::sim::SensorFault::kStale);
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kFault; }, 20));
  rig.fault_all_lidars(drivers::sim::SensorFault::kNone);
  send(rig, dds::CommandKind::kReset, 1);
  rig.step();
  ASSERT_NE(verdict(rig, 1), nullptr);
  EXPECT_THAT(verdict(rig, 1)->reason, HasSubstr("RESET refused: not at rest (v = 0."));
  EXPECT_THAT(verdict(rig, 1)->reason, HasSubstr(" m/s, swing = "));
}

// ------------------------------------------------ the drive stopped by itself

/// After the drive stopped itself and holds the trolley: RESET (re-arms the
/// drive, or clears at once when already at rest), wait for rest, RESET: IDLE.
void expect_reset_rearms_then_clears(LoopRig& rig, std::uint32_t seq) {
  send(rig, dds::CommandKind::kReset, seq);
  rig.step();
  ASSERT_NE(verdict(rig, seq), nullptr);
  if (rig.loop().mode() != Mode::kIdle) {
    EXPECT_THAT(verdict(rig, seq)->reason, HasSubstr("the drive is re-armed"));
    // The braking controller holds a residual swing near the rest bound
    // (its own rest_swing_rad is looser than the supervisor's), so rest may
    // flicker: a RESET refused as "not at rest" is sent again.
    std::uint32_t next = seq + 1;
    for (int attempt = 0; attempt < 10 && rig.loop().mode() != Mode::kIdle; ++attempt, ++next) {
      ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.at_rest; }, 400))
          << "the braking controller damps the swing";
      EXPECT_EQ(rig.loop().mode(), Mode::kFault) << "still latched";
      send(rig, dds::CommandKind::kReset, next);
      rig.step();
      ASSERT_NE(verdict(rig, next), nullptr);
      if (verdict(rig, next)->kind != dds::EventKind::kCommandApplied) {
        EXPECT_THAT(verdict(rig, next)->reason, HasSubstr("not at rest")) << "the only reason left";
      }
    }
  }
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
  for (int i = 0; i < 3; ++i) rig.step();
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kEnabled);
  EXPECT_EQ(rig.records().back().fault_flags, 0u);
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
}

TEST(FailSafeLoop, TheDrivesCommandTimeoutCodeIsAFaultOfItsOwnAndOneResetAtRestReArms) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.25; }, 200));
  rig.skip(drivers::from_seconds(0.3));  // longer than the drive's command_timeout_s
  rig.step();
  const CycleRecord& r = rig.records().back();
  EXPECT_NE(r.fault_flags & kFaultDriveCommandTimeout, 0u) << r.fault_flags;
  EXPECT_EQ(r.mode, Mode::kFault);
  for (int i = 0; i < 100; ++i) rig.step();
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.01);
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kQuickStop) << "held by the drive";
  // The held trolley leaves the payload swinging: the first RESET re-arms
  // the drive, the braking controller damps the swing, a second RESET at
  // rest leaves FAULT.
  expect_reset_rearms_then_clears(rig, 1);
  record_fault_row(
      "drive command timeout (EMCY 0x8250)", "DriveFeedback.fault_code 0x8250",
      "the drive's own quick stop, held; the loop commands nothing",
      "FAULT until RESET at rest (re-arms the drive)",
      "FailSafeLoop.TheDrivesCommandTimeoutCodeIsAFaultOfItsOwnAndOneResetAtRestReArms");
}

TEST(FailSafeLoop, TheDrivesHeartbeatCodeIsAFaultOfItsOwn) {
  // The CiA 402 drive's heartbeat consumer (0x1016) stopped it: EMCY 0x8130.
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.25; }, 200));
  rig.drive().inject_fault(rig.now(), kDriveCodeHeartbeat);
  rig.step();
  EXPECT_NE(rig.records().back().fault_flags & kFaultDriveHeartbeat, 0u)
      << rig.records().back().fault_flags;
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);
  EXPECT_EQ(rig.loop().counters().faults_raised[10], 1u) << "counted by cause (bit 10)";
  bool named = false;
  for (const dds::EventRecord& e : rig.events()) {
    named |= e.kind == dds::EventKind::kFault &&
             std::string(e.reason).find("heartbeat lost (EMCY 0x8130)") != std::string::npos;
  }
  EXPECT_TRUE(named) << "the FAULT event names the cause";
  record_fault_row("drive heartbeat lost (EMCY 0x8130)", "DriveFeedback.fault_code 0x8130",
                   "the loop commands nothing (the drive has stopped)",
                   "FAULT until RESET at rest (re-arms the drive)",
                   "FailSafeLoop.TheDrivesHeartbeatCodeIsAFaultOfItsOwn");
}

// --------------------------------------------------------------------- stalls

/// Moving towards the person, the control thread stalls for `gap_s` at
/// `t_stall_s` (the world and the sim drive go on: its command timeout stops
/// the trolley by itself), then the loop runs again. No collision, and a
/// defined state after: FAULT latched when the drive stopped itself, or the
/// run goes on as without the stall when the stall was shorter than the
/// drive's command timeout.
void expect_stall_ends_safe(double t_stall_s, double gap_s) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([&](const CycleRecord& r) { return r.t_s >= t_stall_s; }, 400));
  const Mode before = rig.records().back().mode;
  ASSERT_TRUE(before == Mode::kMoving || before == Mode::kBraking)
      << "the stall must come while moving towards the person";
  double front = payload_front(rig, rig.truth());
  rig.skip(drivers::from_seconds(gap_s));
  // The world's history covers the stall where it keeps it; the rest is
  // checked at the cycles and at rest.
  front = std::max(front, step_tracking_front(rig, 200));
  front = std::max(front, payload_front(rig, rig.truth()));
  const std::string label =
      "stall " + std::to_string(gap_s) + " s at t = " + std::to_string(t_stall_s) + " s";
  EXPECT_LT(front, kPersonFaceM) << label << ": collision";
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.01) << label;
  for (const CycleRecord& r : rig.records()) {
    ASSERT_TRUE(std::isfinite(r.x_m) && std::isfinite(r.theta_rad) && std::isfinite(r.force_n))
        << label << ", t=" << r.t_s;
  }
  const double timeout_s = rig.drive().config().command_timeout_s;
  if (gap_s > timeout_s) {
    EXPECT_EQ(rig.loop().mode(), Mode::kFault) << label;
    EXPECT_TRUE(rig.drive().command_timeout_at().has_value()) << label;
    SCOPED_TRACE(label);
    expect_reset_rearms_then_clears(rig, 77);
  } else {
    EXPECT_EQ(rig.loop().mode(), Mode::kHolding) << label << ": the run went on";
  }
}

/// When the run without a stall takes its braking decision.
double decision_time_s() {
  static const double t = [] {
    LoopRig rig;
    rig.step_until([](const CycleRecord& r) { return r.braking_started; }, 400);
    return rig.records().back().t_s;
  }();
  return t;
}

TEST(FailSafeLoop, StallsOfTheLoopWhileMovingTowardsThePersonEndSafe) {
  // Accelerating (1 s); at full speed a second before the braking decision;
  // in the last cycle before it; half a second into the braking.
  const double tb = decision_time_s();
  ASSERT_GT(tb, 1.5);
  for (const double t : {1.0, tb - 0.8, tb - 0.05, tb + 0.5}) {
    for (const double gap : {0.1, 0.3, 1.1, 5.0}) expect_stall_ends_safe(t, gap);
  }
  record_fault_row("control thread stall 0.1 s (shorter than the drive's command timeout)",
                   "none needed", "the run goes on", "as without the stall",
                   "FailSafeLoop.StallsOfTheLoopWhileMovingTowardsThePersonEndSafe");
  for (const char* gap : {"0.3", "1.1", "5"}) {
    record_fault_row(std::string("control thread stall ") + gap + " s",
                     "the drive: no command for command_timeout_s (0x8250)",
                     "the drive's own quick stop; the loop latches FAULT",
                     "FAULT until RESET at rest",
                     "FailSafeLoop.StallsOfTheLoopWhileMovingTowardsThePersonEndSafe");
  }
}

// ------------------------------------------------------------------ shutdown

TEST(FailSafeLoop, AtTheStopTimeoutTheDriveIsQuickStoppedNotDisabledWhileMoving) {
  LoopRig rig;
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.25; }, 200));
  rig.loop().set_shutdown_timeout(0.1);  // shorter than any braking
  rig.loop().request_shutdown();
  bool running = true;
  int cycles = 0;
  for (; running && cycles < 200; ++cycles) {
    running = rig.step();
    if (running) {
      EXPECT_NE(rig.drive().state(), drivers::DriveState::kDisabled);
    }
  }
  ASSERT_FALSE(running);
  EXPECT_EQ(rig.loop().counters().drive_quick_stops, 1u);
  // The shutdown's own quick stop leaves the drive not enabled on purpose: no fault.
  EXPECT_EQ(rig.loop().counters().faults_raised[static_cast<std::size_t>(
                std::countr_zero(static_cast<std::uint32_t>(kFaultDriveState)))],
            0u);
  EXPECT_NE(rig.loop().mode(), Mode::kFault);
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.02) << "disabled only once the ramp had stopped it";
  EXPECT_LE(cycles, 2 + static_cast<int>((0.1 + ControlLoop::kQuickStopAllowanceS) / 0.05) + 1);
  record_fault_row("SIGTERM, not at rest after --stop-timeout", "the shutdown's time is up",
                   "the drive's quick stop, disabled at rest or 1.5 s later",
                   "drive disabled, craned exits",
                   "FailSafeLoop.AtTheStopTimeoutTheDriveIsQuickStoppedNotDisabledWhileMoving");
}

}  // namespace
}  // namespace craned::daemon
