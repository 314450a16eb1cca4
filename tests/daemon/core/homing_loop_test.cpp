// Homing in the control loop (homing.method: drive) on the simulated crane:
// GOTO refused before homing and accepted after, HOME and its verdicts, the
// homed frame (x = drive position + position_offset_m) that the travel
// limits are checked against, a lost reference, a failed homing, and the
// homing configuration's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

using safety::Mode;
using testing::LoopRig;

dds::CommandRecord command(dds::CommandKind kind, std::uint32_t seq, double target = 0.0) {
  dds::CommandRecord c;
  c.kind = kind;
  c.sequence = seq;
  c.target_m = target;
  dds::set_text(c.sender, "operator-7");
  return c;
}

/// The trolley stands at world x = 0.3 on an incremental encoder (it reads 0
/// there), a reference switch at world x = 0.5, homing.method drive with
/// home_offset_m = 0.5: after homing the drive's position is the world's x.
void incremental_with_switch(YAML::Node& root) {
  testing::armed_without_goto(root);
  root["world"]["initial_state"]["x_m"] = 0.3;
  YAML::Node p = root["drivers"]["trolley_drive"]["parameters"];
  p["encoder"] = "incremental";
  p["reference_switch_x_m"] = 0.5;
  root["homing"]["method"] = "drive";
  root["homing"]["timeout_s"] = 30.0;
  root["homing"]["drive"]["method"] = 19;
  root["homing"]["drive"]["switch_speed_mps"] = 0.05;
  root["homing"]["drive"]["acceleration_mps2"] = 0.1;
  root["homing"]["drive"]["home_offset_m"] = 0.5;
}

/// The verdict event for command `seq`, or nullptr.
const dds::EventRecord* verdict(const LoopRig& rig, std::uint32_t seq) {
  for (const auto& e : rig.events()) {
    if ((e.kind == dds::EventKind::kCommandApplied || e.kind == dds::EventKind::kCommandRefused) &&
        e.command_sequence == seq) {
      return &e;
    }
  }
  return nullptr;
}

/// HOME (sequence 1) and the cycles until homed; false if it never was.
bool home(LoopRig& rig) {
  rig.step();
  if (!rig.channels().commands.try_push(command(dds::CommandKind::kHome, 1))) return false;
  return rig.step_until(
      [](const CycleRecord& r) {
        return r.homing == static_cast<std::uint32_t>(HomingState::kHomed);
      },
      600);
}

TEST(Homing, WithoutAHomingSectionTheTrolleyIsHomedAndHomeIsRefused) {
  LoopRig rig(testing::armed_without_goto);
  rig.step();
  EXPECT_EQ(rig.loop().homing(), HomingState::kHomed);
  EXPECT_EQ(rig.records().back().homing, static_cast<std::uint32_t>(HomingState::kHomed));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kHome, 1)));
  rig.step();
  const dds::EventRecord* v = verdict(rig, 1);
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->kind, dds::EventKind::kCommandRefused);
  EXPECT_NE(std::string(v->reason).find("homing.method is none"), std::string::npos) << v->reason;
}

TEST(Homing, GotoIsRefusedBeforeHomingAndAcceptedAfter) {
  LoopRig rig(incremental_with_switch);
  for (int i = 0; i < 5; ++i) rig.step();
  EXPECT_EQ(rig.loop().homing(), HomingState::kUnhomed);
  EXPECT_NEAR(rig.records().back().x_m, 0.0, 1e-3) << "incremental: 0 where it stands";
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 1, 1.0)));
  rig.step();
  const dds::EventRecord* v = verdict(rig, 1);
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->kind, dds::EventKind::kCommandRefused);
  EXPECT_NE(std::string(v->reason).find("not homed"), std::string::npos) << v->reason;
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
  // STOP still works (and is answered) before homing.
  ASSERT_TRUE(rig.channels().stops.try_push(command(dds::CommandKind::kStop, 2)));
  rig.step();
  ASSERT_NE(verdict(rig, 2), nullptr);

  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kHome, 3)));
  rig.step();
  ASSERT_NE(verdict(rig, 3), nullptr);
  EXPECT_EQ(verdict(rig, 3)->kind, dds::EventKind::kCommandApplied) << verdict(rig, 3)->reason;
  EXPECT_EQ(rig.loop().homing(), HomingState::kHoming);
  // A GOTO during the homing is refused too.
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 4, 1.0)));
  rig.step();
  EXPECT_EQ(verdict(rig, 4)->kind, dds::EventKind::kCommandRefused);
  ASSERT_TRUE(rig.step_until(
      [](const CycleRecord& r) {
        return r.homing != static_cast<std::uint32_t>(HomingState::kHoming);
      },
      600));
  ASSERT_EQ(rig.loop().homing(), HomingState::kHomed);
  EXPECT_EQ(rig.records().back().fault_flags, 0u);
  // The homed frame is the world's: x = true x.
  for (int i = 0; i < 20; ++i) rig.step();
  EXPECT_NEAR(rig.records().back().x_m, rig.truth()(kX), 2e-3);
  EXPECT_NEAR(rig.truth()(kX), 0.5, 0.05) << "stopped just past the switch";

  // Away from the person at 1.2 m: to -0.2 m, in the homed frame.
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 5, -0.2)));
  rig.step();
  EXPECT_EQ(verdict(rig, 5)->kind, dds::EventKind::kCommandApplied) << verdict(rig, 5)->reason;
  EXPECT_EQ(rig.loop().mode(), Mode::kMoving);
  const bool arrived =
      rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kIdle; }, 600);
  ASSERT_TRUE(arrived) << safety::to_string(rig.loop().mode());
  EXPECT_NEAR(rig.truth()(kX), -0.2, 0.02) << "arrived at the target in the homed frame";
}

TEST(Homing, TravelLimitsAreCheckedAgainstTheHomedPosition) {
  // An absolute encoder whose zero is 1.0 m left of the hall's: offset +1.0.
  // The trolley stands at world 0.0, the drive reads -1.0: homed x = 0.0.
  LoopRig rig([](YAML::Node& root) {
    testing::armed_without_goto(root);
    root["homing"]["method"] = "offset";
    root["homing"]["position_offset_m"] = -1.0;
  });
  for (int i = 0; i < 5; ++i) rig.step();
  // The drive reads world x (absolute); x = world - 1.0 = -1.0 is beyond
  // x_min - travel_margin (-0.7): implausible, a fault at once.
  EXPECT_NE(rig.records().back().fault_flags & kFaultDriveImplausible, 0u);

  LoopRig ok([](YAML::Node& root) {
    testing::armed_without_goto(root);
    root["homing"]["method"] = "offset";
    root["homing"]["position_offset_m"] = 0.2;
  });
  for (int i = 0; i < 5; ++i) ok.step();
  EXPECT_EQ(ok.records().back().fault_flags, 0u);
  EXPECT_EQ(ok.loop().homing(), HomingState::kHomed);
  EXPECT_NEAR(ok.records().back().x_m, 0.2, 2e-3);
}

TEST(Homing, ALostReferenceMakesTheTrolleyUnhomedAgain) {
  LoopRig rig(incremental_with_switch);
  ASSERT_TRUE(home(rig));
  rig.drive().forget_homing(rig.now());
  rig.step();
  EXPECT_EQ(rig.loop().homing(), HomingState::kUnhomed);
  bool lost_event = false;
  for (const auto& e : rig.events()) {
    lost_event |= e.kind == dds::EventKind::kFault &&
                  std::string(e.reason).find("homing lost") != std::string::npos;
  }
  EXPECT_TRUE(lost_event);
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 2, 1.0)));
  rig.step();
  EXPECT_EQ(verdict(rig, 2)->kind, dds::EventKind::kCommandRefused);
}

TEST(Homing, AReferenceLostWhileMovingStopsTheMotion) {
  LoopRig rig(incremental_with_switch);
  ASSERT_TRUE(home(rig));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 2, -0.4)));
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps < -0.05; }, 200));
  rig.drive().forget_homing(rig.now());
  rig.step();
  rig.step();
  EXPECT_EQ(rig.loop().homing(), HomingState::kUnhomed);
  EXPECT_NE(rig.loop().mode(), Mode::kMoving) << "the STOP took over";
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kIdle; }, 400));
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.01);
}

// Homing again after an earlier GOTO: the old target was in the old frame,
// so nothing may drive towards it in the new one. After the second homing
// IDLE holds the trolley where the homing left it.
TEST(Homing, HomingAgainAfterAGotoStartsNoMotionTowardsTheOldTarget) {
  LoopRig rig(incremental_with_switch);
  ASSERT_TRUE(home(rig));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 2, -0.3)));
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps < -0.05; }, 200));
  ASSERT_TRUE(
      rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kIdle && r.at_rest; }, 1200))
      << "mode " << safety::to_string(rig.loop().mode()) << " x " << rig.truth()(kX) << " v "
      << rig.truth()(kV);
  ASSERT_NEAR(rig.truth()(kX), -0.3, 0.01);
  rig.drive().forget_homing(rig.now());  // the drive now reads 0 here: world x = -0.3
  rig.step();
  ASSERT_EQ(rig.loop().homing(), HomingState::kUnhomed);
  // The frame jumped with the lost reference: at rest again before HOME.
  ASSERT_TRUE(
      rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kIdle && r.at_rest; }, 200));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kHome, 3)));
  rig.step();
  ASSERT_NE(verdict(rig, 3), nullptr);
  ASSERT_EQ(verdict(rig, 3)->kind, dds::EventKind::kCommandApplied) << verdict(rig, 3)->reason;
  ASSERT_TRUE(rig.step_until(
      [](const CycleRecord& r) {
        return r.homing == static_cast<std::uint32_t>(HomingState::kHomed);
      },
      1200));
  const double homed_at_m = rig.truth()(kX);
  ASSERT_NEAR(homed_at_m, 0.5, 0.05) << "homed on the switch";
  double furthest_m = 0.0;
  for (int i = 0; i < 200; ++i) {
    rig.step();
    furthest_m = std::max(furthest_m, std::abs(rig.truth()(kX) - homed_at_m));
  }
  // The homing leaves the trolley creeping (a few cm/s): held, it stops
  // within a few cm and stays; towards the old target it would travel 0.8 m.
  EXPECT_LT(furthest_m, 0.05) << "the trolley moved towards the target of the old frame";
  EXPECT_LT(std::abs(rig.truth()(kX) - homed_at_m), 0.02);
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.005) << "held at rest";
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
}

TEST(Homing, AHomingThatTimesOutEndsWithTheDriveStoppedAndNoMotion) {
  LoopRig rig([](YAML::Node& root) {
    incremental_with_switch(root);
    root["drivers"]["trolley_drive"]["parameters"]["reference_switch_x_m"] = 5.0;  // far
    root["homing"]["timeout_s"] = 2.0;
  });
  rig.step();
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kHome, 1)));
  ASSERT_TRUE(rig.step_until(
      [](const CycleRecord& r) {
        return r.homing == static_cast<std::uint32_t>(HomingState::kFailed);
      },
      200));
  EXPECT_TRUE(rig.has_event(dds::EventKind::kFault));
  for (int i = 0; i < 60; ++i) rig.step();
  EXPECT_LT(std::abs(rig.truth()(kV)), 0.01) << "the drive stopped";
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 2, 1.0)));
  rig.step();
  EXPECT_EQ(verdict(rig, 2)->kind, dds::EventKind::kCommandRefused);
}

TEST(Homing, ConfigurationErrorsNameTheFieldAndValue) {
  const auto error_of = [](const std::function<void(YAML::Node&)>& edit) -> std::string {
    try {
      LoopRig rig(edit);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of([](YAML::Node& r) { r["homing"]["method"] = "magic"; }).find("homing.method"),
            std::string::npos);
  EXPECT_NE(error_of([](YAML::Node& r) {
              r["homing"]["method"] = "none";
              r["homing"]["position_offset_m"] = 0.1;
            }).find("position_offset_m"),
            std::string::npos);
  EXPECT_NE(
      error_of([](YAML::Node& r) { r["homing"]["method"] = "offset"; }).find("position_offset_m"),
      std::string::npos);
  EXPECT_NE(error_of([](YAML::Node& r) {
              incremental_with_switch(r);
              r["homing"]["drive"]["method"] = 0;
            }).find("method"),
            std::string::npos);
  EXPECT_NE(error_of([](YAML::Node& r) {
              incremental_with_switch(r);
              r["homing"]["drive"]["speed"] = 1;
            }).find("speed"),
            std::string::npos);
  EXPECT_NE(error_of([](YAML::Node& r) {
              incremental_with_switch(r);
              r["homing"].remove("timeout_s");
            }).find("timeout_s"),
            std::string::npos);
}

}  // namespace
}  // namespace craned::daemon
