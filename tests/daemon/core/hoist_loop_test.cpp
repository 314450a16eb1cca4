// The rope length input in the loop (craned.yaml hoist:, issue 15): a
// length the learned model covers runs without a fault; a stale sensor, a
// NaN, a jump faster than the hoist, and a length the model does not cover
// each raise their fault, latch FAULT and brake the crane to rest with the
// braking controller (the state is valid and the drive controllable), as the
// swing encoder's faults do.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "craned/daemon/control_loop.hpp"
#include "fault_matrix.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

using safety::Mode;
using testing::LoopRig;

// crane.hoist: a hoist whose range the learned model (for 1.6 m) covers with
// hoist.covered_tolerance_m = 0.1 m (as far as craned lets it: a tenth of
// the rope).
void with_hoist(YAML::Node& crane) {
  YAML::Node h = crane["crane"]["hoist"];
  h["min_length_m"] = 1.5;
  h["max_length_m"] = 1.7;
  h["speed_max_mps"] = 0.5;
  h["accel_max_mps2"] = 0.5;
}

std::function<void(YAML::Node&)> hoist_section(const std::string& profile = "") {
  return [profile](YAML::Node& root) {
    YAML::Node h = root["hoist"];
    h["sensor"]["type"] = "sim";
    h["sensor"]["parameters"]["sample_period_s"] = 0.01;
    h["covered_tolerance_m"] = 0.1;
    h["margin_m"] = 0.01;
    if (!profile.empty()) root["world"]["hoist"] = YAML::Load(profile);
  };
}

constexpr std::uint32_t kRopeFlags =
    kFaultRopeStale | kFaultRopeImplausible | kFaultRopeOutsideModel;

// Moving at > 0.1 m/s, `fault`, then FAULT with `flag` (and no other rope
// flag but those in `also`), the fault event, the crane at rest, latched, the
// drive still enabled (braked by the controller, not the drive's ramp).
void expect_rope_fault(LoopRig& rig, const std::function<void()>& fault, std::uint32_t flag,
                       std::uint32_t also = 0) {
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  EXPECT_EQ(rig.records().back().fault_flags, 0u);
  fault();
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kFault; }, 20));
  EXPECT_NE(rig.records().back().fault_flags & flag, 0u) << rig.records().back().fault_flags;
  EXPECT_EQ(rig.records().back().fault_flags & ~(flag | also) & kRopeFlags, 0u)
      << rig.records().back().fault_flags;
  EXPECT_TRUE(rig.has_event(dds::EventKind::kFault));
  for (int i = 0; i < 400 && std::abs(rig.truth()(kV)) > 2e-3; ++i) rig.step();
  EXPECT_LT(std::abs(rig.truth()(kV)), 2e-3);
  EXPECT_LT(std::abs(rig.truth()(kTheta)), rig.config().crane.theta_max_rad);
  EXPECT_EQ(rig.loop().mode(), Mode::kFault) << "a fault stays latched";
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kEnabled);
}

TEST(HoistLoop, ARopeLengthTheModelCoversRunsWithoutAFault) {
  // The hoist lowers the rope 1.6 -> 1.615 m while the crane travels.
  LoopRig rig(hoist_section("[{from_s: 0.5, speed_mps: 0.01, target_m: 1.615}]"),
              "config/crane.yaml", with_hoist);
  ASSERT_NE(rig.system().rope_length_sensor, nullptr);
  std::uint32_t flags = 0;
  double top_speed = 0.0;
  for (int i = 0; i < 200; ++i) {
    rig.step();
    flags |= rig.records().back().fault_flags;
    top_speed = std::max(top_speed, rig.records().back().v_mps);
  }
  EXPECT_EQ(flags, 0u);
  EXPECT_GT(top_speed, 0.1);
  EXPECT_NEAR(rig.system().world->rope().length_m, 1.615, 1e-5);
}

TEST(HoistLoop, AStaleRopeLengthSensorTripsAfterMaxStaleCyclesAndBrakes) {
  LoopRig rig(hoist_section(), "config/crane.yaml", with_hoist);
  const int limit = rig.config().hoist.staleness.max_stale_cycles;
  expect_rope_fault(
      rig,
      [&] {
        rig.hoist_encoder().inject_fault(drivers::sim::SensorFault::kStale);
        for (int i = 1; i < limit; ++i) {
          rig.step();
          EXPECT_EQ(rig.records().back().fault_flags, 0u) << "cycle " << i << " is tolerated";
        }
      },
      kFaultRopeStale);
  record_fault_row("rope length sensor stale (hoist.sensor)",
                   "hoist.staleness.max_stale_cycles stale samples in a row",
                   "braking MPC (state valid, drive controllable)", "FAULT until RESET at rest",
                   "HoistLoop.AStaleRopeLengthSensorTripsAfterMaxStaleCyclesAndBrakes");
}

TEST(HoistLoop, ANaNRopeLengthIsImplausibleAtOnce) {
  LoopRig rig(hoist_section(), "config/crane.yaml", with_hoist);
  expect_rope_fault(
      rig,
      [&] {
        rig.hoist_encoder().inject_offset(std::numeric_limits<double>::quiet_NaN());
        rig.step();
        rig.step();  // the sample of the cycle after (sample period 10 ms)
        EXPECT_NE(rig.records().back().fault_flags & kFaultRopeImplausible, 0u);
      },
      kFaultRopeImplausible, /*also=*/kFaultRopeStale);  // implausible samples are stale too
  record_fault_row(
      "rope length implausible (NaN, outside the hoist's range, faster than the hoist)",
      "each new sample: finite, crane.hoist range +- hoist.margin_m, "
      "|dl| <= speed_max_mps dt + margin_m",
      "braking MPC (state valid, drive controllable)", "FAULT until RESET at rest",
      "HoistLoop.ANaNRopeLengthIsImplausibleAtOnce");
}

TEST(HoistLoop, ARopeLengthJumpFasterThanTheHoistIsImplausible) {
  LoopRig rig(hoist_section(), "config/crane.yaml", with_hoist);
  // 0.08 m between two cycles' samples (50 ms): the hoist makes at most
  // 0.025 m (+ the 0.01 m margin); the length itself (1.68 m) is within the
  // range and what the model covers.
  expect_rope_fault(
      rig,
      [&] {
        rig.hoist_encoder().inject_offset(0.08);
        rig.step();
        EXPECT_EQ(rig.records().back().fault_flags & kRopeFlags, kFaultRopeImplausible);
      },
      kFaultRopeImplausible);
}

TEST(HoistLoop, ARopeLengthTheLearnedModelDoesNotCoverBrakes) {
  // The hoist lowers to 1.7 m (within its range) and the drum encoder reads
  // 6 mm long: 1.706 m, within the range + margin, plausible, but 0.106 m
  // from the model's 1.6 m, beyond covered_tolerance_m.
  LoopRig rig(hoist_section("[{from_s: 0.0, speed_mps: 0.05, target_m: 1.7}]"), "config/crane.yaml",
              with_hoist);
  rig.hoist_encoder().inject_offset(0.006);
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kFault; }, 200));
  const std::uint32_t flags = rig.records().back().fault_flags;
  EXPECT_NE(flags & kFaultRopeOutsideModel, 0u) << flags;
  EXPECT_EQ(flags & (kFaultRopeStale | kFaultRopeImplausible), 0u) << flags;
  EXPECT_GT(rig.system().world->rope().length_m + 0.006, 1.7);
  EXPECT_TRUE(rig.has_event(dds::EventKind::kFault));
  for (int i = 0; i < 400 && std::abs(rig.truth()(kV)) > 2e-3; ++i) rig.step();
  EXPECT_LT(std::abs(rig.truth()(kV)), 2e-3);
  EXPECT_EQ(rig.loop().mode(), Mode::kFault);
  EXPECT_EQ(rig.drive().state(), drivers::DriveState::kEnabled);
  record_fault_row("rope length outside what the learned model covers",
                   "each fresh sample: |l - crane.rope_length_m| > hoist.covered_tolerance_m",
                   "braking MPC (state valid, drive controllable)", "FAULT until RESET at rest",
                   "HoistLoop.ARopeLengthTheLearnedModelDoesNotCoverBrakes");
}

}  // namespace
}  // namespace craned::daemon
