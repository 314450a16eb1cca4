// Supervisor: every mode transition of supervisor.hpp.
#include "craned/safety/supervisor.hpp"

#include <gtest/gtest.h>

using namespace craned::safety;

namespace {

constexpr double kT = 0.05;

struct Rig {
  explicit Rig(SupervisorSettings s = {}) : sup(s) {}
  Supervisor sup;
  double t = 0.0;
  SupervisorInput in;  // the persistent inputs (levels); commands are cleared after each step

  SupervisorOutput step() {
    in.t_s = t;
    SupervisorOutput out = sup.step(in);
    in.commands = Commands{};
    t += kT;
    return out;
  }
  SupervisorOutput go_to(double target) {
    in.commands.go_to = true;
    in.commands.target_m = target;
    return step();
  }
  void obstacle(double d, double zone, double front_reach = 0.0) {
    in.obstacle_present = true;
    in.obstacle_distance_m = d;
    in.zone_length_m = zone;
    in.front_reach_m = front_reach;
  }
  void no_obstacle() { in.obstacle_present = false; }
  // IDLE -> MOVING -> BRAKING on an obstacle -> HOLDING.
  void to_holding() {
    go_to(2.0);
    obstacle(0.5, 0.6, 0.4);
    step();
    in.at_rest = true;
    step();
    ASSERT_EQ(sup.mode(), Mode::kHolding);
  }
};

bool has(const SupervisorOutput& out, EventType type) {
  for (const Event& e : out.events) {
    if (e.type == type) return true;
  }
  return false;
}

const Event* find(const SupervisorOutput& out, EventType type) {
  for (const Event& e : out.events) {
    if (e.type == type) return &e;
  }
  return nullptr;
}

RefusalInfo refusal(const SupervisorOutput& out) {
  const Event* e = find(out, EventType::kCommandRejected);
  return e != nullptr ? RefusalInfo{e->refusal, e->value, e->value2} : RefusalInfo{};
}

bool rejected(const SupervisorOutput& out, Command c) {
  for (const Event& e : out.events) {
    if (e.type == EventType::kCommandRejected && e.command == c) return true;
  }
  return false;
}

}  // namespace

TEST(Supervisor, StartsIdleWithZeroForce) {
  Rig r;
  r.in.at_rest = true;
  const auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kIdle);
  EXPECT_EQ(out.actuation, Actuation::kHold);
  EXPECT_FALSE(out.start_nominal || out.start_braking);
  EXPECT_FALSE(out.has_target);
}

TEST(Supervisor, IdleToMovingOnGoto) {
  Rig r;
  const auto out = r.go_to(1.8);
  EXPECT_EQ(out.mode, Mode::kMoving);
  EXPECT_TRUE(out.start_nominal);
  EXPECT_EQ(out.actuation, Actuation::kNominal);
  EXPECT_TRUE(out.has_target);
  EXPECT_DOUBLE_EQ(out.target_m, 1.8);
  const Event* e = find(out, EventType::kModeChange);
  ASSERT_NE(e, nullptr);
  EXPECT_EQ(e->from, Mode::kIdle);
  EXPECT_EQ(e->to, Mode::kMoving);
}

TEST(Supervisor, MovingKeepsMovingWhileTheObstacleIsOutsideTheZone) {
  Rig r;
  r.go_to(1.8);
  r.obstacle(0.61, 0.60, 0.5);
  const auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kMoving);
  EXPECT_FALSE(out.start_nominal);  // started once, not every cycle
  EXPECT_FALSE(has(out, EventType::kBrakeDecision));
}

TEST(Supervisor, MovingToBrakingWhenTheObstacleEntersTheZone) {
  Rig r;
  r.go_to(1.8);
  r.obstacle(0.60, 0.60, 0.51);  // d <= L
  const auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kBraking);
  EXPECT_TRUE(out.start_braking);
  EXPECT_EQ(out.actuation, Actuation::kBraking);
  EXPECT_EQ(out.reason, BrakeReason::kObstacle);
  const Event* d = find(out, EventType::kBrakeDecision);
  ASSERT_NE(d, nullptr);
  EXPECT_DOUBLE_EQ(d->value, 0.60);
  EXPECT_DOUBLE_EQ(d->value2, 0.60);
  EXPECT_FALSE(has(out, EventType::kUnavoidable));
}

TEST(Supervisor, ObstacleTooCloseStillBrakesAndRaisesUnavoidable) {
  Rig r;
  r.go_to(1.8);
  r.obstacle(0.30, 0.60, 0.51);  // d < front reach: the payload would get there
  r.in.impact_speed_mps = 0.12;
  const auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kBraking);
  EXPECT_TRUE(out.start_braking);
  const Event* u = find(out, EventType::kUnavoidable);
  ASSERT_NE(u, nullptr);
  EXPECT_DOUBLE_EQ(u->value, 0.12);
  EXPECT_DOUBLE_EQ(u->value2, 0.30);
}

TEST(Supervisor, MovingToBrakingOnStopThenIdleAtRest) {
  Rig r;
  r.go_to(1.8);
  auto out = r.step();
  r.in.commands.stop = true;
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kBraking);
  EXPECT_TRUE(out.start_braking);
  EXPECT_EQ(out.reason, BrakeReason::kStop);
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kBraking);  // not yet at rest
  EXPECT_FALSE(out.start_braking);
  r.in.at_rest = true;
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kIdle);
  EXPECT_EQ(out.actuation, Actuation::kHold);  // keeps the braking controller holding
}

TEST(Supervisor, MovingToIdleOnArrival) {
  Rig r;
  r.go_to(1.8);
  r.in.arrived = true;
  const auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kIdle);
  EXPECT_TRUE(has(out, EventType::kArrived));
}

TEST(Supervisor, GotoWhileMovingRetargets) {
  Rig r;
  r.go_to(1.8);
  const auto out = r.go_to(0.9);
  EXPECT_EQ(out.mode, Mode::kMoving);
  EXPECT_TRUE(out.start_nominal);
  EXPECT_DOUBLE_EQ(out.target_m, 0.9);
}

TEST(Supervisor, BrakingForAnObstacleEndsHoldingAtRest) {
  Rig r;
  r.go_to(1.8);
  r.obstacle(0.5, 0.6, 0.4);
  r.step();
  auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kBraking);
  r.in.at_rest = true;
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kHolding);
  EXPECT_EQ(out.actuation, Actuation::kBraking);
  EXPECT_FALSE(out.start_braking);  // the same braking controller keeps running
}

TEST(Supervisor, StopWhileBrakingForAnObstacleEndsIdle) {
  Rig r;
  r.go_to(1.8);
  r.obstacle(0.5, 0.6, 0.4);
  r.step();
  r.in.commands.stop = true;
  auto out = r.step();
  EXPECT_EQ(out.reason, BrakeReason::kStop);
  r.in.at_rest = true;
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kIdle);
}

TEST(Supervisor, GotoWhileBrakingIsRejected) {
  Rig r;
  r.go_to(1.8);
  r.obstacle(0.5, 0.6, 0.4);
  r.step();
  const auto out = r.go_to(3.0);
  EXPECT_EQ(out.mode, Mode::kBraking);
  EXPECT_TRUE(rejected(out, Command::kGoto));
  EXPECT_DOUBLE_EQ(out.target_m, 1.8);
}

// HOLDING's way out is decided by SafetyCycle (path_clear, goto_allowed: the
// corridor towards the target covered, clear for clear_time_s, the zone of
// the move fits; tests/safety/direction_test.cpp); here the supervisor's use of it.
TEST(Supervisor, HoldingAutoResumesOnlyWhenTheWayIsClear) {
  SupervisorSettings s;
  s.auto_resume = true;
  Rig r(s);
  r.to_holding();
  r.in.path_clear = false;
  for (int i = 0; i < 40; ++i) EXPECT_EQ(r.step().mode, Mode::kHolding);
  r.in.path_clear = true;
  const SupervisorOutput out = r.step();
  EXPECT_EQ(out.mode, Mode::kMoving);
  EXPECT_TRUE(out.start_nominal);
  EXPECT_DOUBLE_EQ(out.target_m, 2.0);
}

TEST(Supervisor, HoldingRefusesAResumeWithTheReasonUntilTheWayIsClear) {
  SupervisorSettings s;
  s.auto_resume = false;
  Rig r(s);
  r.to_holding();
  r.in.path_clear = false;
  r.in.path_refusal = {Refusal::kNotClearLongEnough, 0.4, 2.0};
  r.in.commands.resume = true;
  auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kHolding);
  ASSERT_TRUE(rejected(out, Command::kResume));
  EXPECT_EQ(refusal(out).why, Refusal::kNotClearLongEnough);
  EXPECT_DOUBLE_EQ(refusal(out).value, 0.4);
  EXPECT_DOUBLE_EQ(refusal(out).value2, 2.0);
  r.in.path_clear = true;
  for (int i = 0; i < 30; ++i) EXPECT_EQ(r.step().mode, Mode::kHolding);  // no auto resume
  r.in.commands.resume = true;
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kMoving);
  EXPECT_TRUE(out.start_nominal);
}

TEST(Supervisor, GotoWhileHoldingMovesWhenAllowedAndIsRefusedWithTheReasonOtherwise) {
  Rig r;
  r.to_holding();
  r.in.goto_allowed = false;
  r.in.goto_refusal = {Refusal::kNotClearLongEnough, 0.0, 2.0};
  auto out = r.go_to(3.0);
  EXPECT_EQ(out.mode, Mode::kHolding);
  ASSERT_TRUE(rejected(out, Command::kGoto));
  EXPECT_EQ(refusal(out).why, Refusal::kNotClearLongEnough);
  EXPECT_DOUBLE_EQ(out.target_m, 2.0);  // the target is unchanged
  r.in.goto_allowed = true;
  out = r.go_to(0.5);
  EXPECT_EQ(out.mode, Mode::kMoving);
  EXPECT_TRUE(out.start_nominal);
  EXPECT_DOUBLE_EQ(out.target_m, 0.5);
  EXPECT_EQ(out.reason, BrakeReason::kNone);
}

TEST(Supervisor, HoldingToIdleOnStop) {
  Rig r;
  r.to_holding();
  r.in.commands.stop = true;
  const auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kIdle);
}

TEST(Supervisor, UncoveredTravelBrakesThenHoldsAndAGotoTowardsAnUncoveredSideIsRefused) {
  Rig r;
  r.in.goto_allowed = false;
  r.in.goto_refusal = {Refusal::kNotCovered, -1.0, 0.0};
  auto out = r.go_to(-1.0);
  EXPECT_EQ(out.mode, Mode::kIdle);
  ASSERT_TRUE(rejected(out, Command::kGoto));
  EXPECT_EQ(refusal(out).why, Refusal::kNotCovered);
  EXPECT_DOUBLE_EQ(refusal(out).value, -1.0);
  r.in.goto_allowed = true;
  EXPECT_EQ(r.go_to(1.0).mode, Mode::kMoving);
  r.in.uncovered = true;  // the scanner of the direction of travel died
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kBraking);
  EXPECT_TRUE(out.start_braking);
  EXPECT_EQ(out.reason, BrakeReason::kUncovered);
  EXPECT_TRUE(has(out, EventType::kCoverageLost));
  r.in.at_rest = true;
  EXPECT_EQ(r.step().mode, Mode::kHolding);
}

TEST(Supervisor, EstopFromEveryModeBrakesAndLatches) {
  for (Mode from : {Mode::kIdle, Mode::kMoving, Mode::kBraking, Mode::kHolding, Mode::kFault}) {
    Rig r;
    if (from == Mode::kMoving) r.go_to(1.0);
    if (from == Mode::kBraking) {
      r.go_to(1.0);
      r.obstacle(0.1, 0.5, 0.4);
      r.step();
      r.no_obstacle();
    }
    if (from == Mode::kHolding) r.to_holding();
    if (from == Mode::kFault) {
      r.in.fault = true;
      r.step();
    }
    ASSERT_EQ(r.sup.mode(), from);
    r.in.commands.estop = true;
    auto out = r.step();
    EXPECT_EQ(out.mode, Mode::kEstop) << to_string(from);
    EXPECT_EQ(out.actuation, Actuation::kBraking);
    // Start the braking controller unless it is already running.
    const bool braking_ran =
        from == Mode::kBraking || from == Mode::kHolding || from == Mode::kFault;
    EXPECT_EQ(out.start_braking, !braking_ran) << to_string(from);
    // Latched: rest, clear obstacles, goto do not release it.
    r.in.at_rest = true;
    r.in.fault = false;
    r.no_obstacle();
    for (int i = 0; i < 10; ++i) EXPECT_EQ(r.step().mode, Mode::kEstop);
    out = r.go_to(2.0);
    EXPECT_EQ(out.mode, Mode::kEstop);
    EXPECT_TRUE(rejected(out, Command::kGoto));
  }
}

TEST(Supervisor, FaultFromEveryModeBrakesAndLatches) {
  for (Mode from : {Mode::kIdle, Mode::kMoving, Mode::kBraking, Mode::kHolding}) {
    Rig r;
    if (from == Mode::kMoving) r.go_to(1.0);
    if (from == Mode::kBraking) {
      r.go_to(1.0);
      r.obstacle(0.1, 0.5, 0.4);
      r.step();
    }
    if (from == Mode::kHolding) r.to_holding();
    ASSERT_EQ(r.sup.mode(), from);
    r.in.fault = true;
    auto out = r.step();
    EXPECT_EQ(out.mode, Mode::kFault) << to_string(from);
    EXPECT_EQ(out.reason, BrakeReason::kFault);
    EXPECT_EQ(out.actuation, Actuation::kBraking);
    r.in.fault = false;  // the fault goes away: still latched
    r.in.at_rest = true;
    for (int i = 0; i < 10; ++i) EXPECT_EQ(r.step().mode, Mode::kFault);
  }
}

TEST(Supervisor, EstopWinsOverFaultAndAFaultDuringEstopStaysEstop) {
  Rig r;
  r.go_to(1.0);
  r.in.fault = true;
  r.in.commands.estop = true;
  EXPECT_EQ(r.step().mode, Mode::kEstop);
  EXPECT_EQ(r.step().mode, Mode::kEstop);
}

TEST(Supervisor, FaultResetOnlyAtRestAndWithTheFaultCleared) {
  Rig r;
  r.go_to(1.0);
  r.in.fault = true;
  r.step();
  r.in.commands.reset = true;  // moving and fault active
  auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kFault);
  EXPECT_TRUE(rejected(out, Command::kReset));
  r.in.at_rest = true;
  r.in.commands.reset = true;  // at rest, fault still active
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kFault);
  EXPECT_TRUE(rejected(out, Command::kReset));
  r.in.fault = false;
  r.in.at_rest = false;
  r.in.commands.reset = true;  // fault cleared, not at rest
  EXPECT_TRUE(rejected(r.step(), Command::kReset));
  r.in.at_rest = true;
  r.in.commands.reset = true;
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kIdle);
  EXPECT_FALSE(out.has_target);
  EXPECT_EQ(r.go_to(1.0).mode, Mode::kMoving);
}

TEST(Supervisor, EstopResetOnlyAtRest) {
  Rig r;
  r.go_to(1.0);
  r.in.commands.estop = true;
  r.step();
  r.in.commands.reset = true;
  auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kEstop);
  EXPECT_TRUE(rejected(out, Command::kReset));
  r.in.at_rest = true;
  r.in.commands.reset = true;
  out = r.step();
  EXPECT_EQ(out.mode, Mode::kIdle);
}

TEST(Supervisor, EstopResetWithAFaultPresentGoesToFault) {
  Rig r;
  r.in.commands.estop = true;
  r.step();
  r.in.fault = true;
  r.in.at_rest = true;
  r.in.commands.reset = true;
  EXPECT_EQ(r.step().mode, Mode::kFault);
}

TEST(Supervisor, ResetInTheSameCycleAsEstopIsRejected) {
  Rig r;
  r.in.at_rest = true;
  r.in.commands.estop = true;
  r.in.commands.reset = true;
  const auto out = r.step();
  EXPECT_EQ(out.mode, Mode::kEstop);
  EXPECT_TRUE(rejected(out, Command::kReset));
}

TEST(Supervisor, CommandsThatDoNotApplyAreRejected) {
  Rig r;
  r.in.commands.resume = true;
  EXPECT_TRUE(rejected(r.step(), Command::kResume));
  r.in.commands.reset = true;
  EXPECT_TRUE(rejected(r.step(), Command::kReset));
  r.go_to(1.0);
  r.in.commands.resume = true;
  EXPECT_TRUE(rejected(r.step(), Command::kResume));
}

TEST(Supervisor, EventListNeverOverflows) {
  EventList list;
  Event e;
  for (int i = 0; i < EventList::kCapacity + 5; ++i) list.push(e);
  EXPECT_EQ(list.count, EventList::kCapacity);
  EXPECT_EQ(list.dropped, 5);
  list.clear();
  EXPECT_EQ(list.count, 0);
}
