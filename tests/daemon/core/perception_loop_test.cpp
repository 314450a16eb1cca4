// Perception in every direction of travel (issue 10), on the simulated
// crane: the nonlinear plant of the sim world, the sim lidars of
// config/craned.yaml (one looking along +x, one along -x), the real
// detectors, SafetyCycle and ControlLoop, stepped in simulated time.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "fault_matrix.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

using safety::Mode;
using testing::LoopRig;

constexpr double kHalfPayload = 0.5 * 0.1 * 1.8;  // w (1 + K) / 2 of config/craned.yaml

struct Box {
  double x_m, y_m = 0.0, length_m = 0.4, width_m = 0.4;
  bool circle = false;
  double appear_s = 0.0;
  double disappear_s = -1.0;  // < 0: never
};

void set_world(YAML::Node& root, double x0_m, const std::vector<Box>& boxes) {
  root["world"]["initial_state"]["x_m"] = x0_m;
  YAML::Node obstacles(YAML::NodeType::Sequence);
  for (const Box& b : boxes) {
    YAML::Node o;
    o["shape"] = b.circle ? "circle" : "box";
    o["x_m"] = b.x_m;
    o["y_m"] = b.y_m;
    o["width_m"] = b.width_m;
    if (!b.circle) o["length_m"] = b.length_m;
    if (b.appear_s > 0.0) o["appear_s"] = b.appear_s;
    if (b.disappear_s >= 0.0) o["disappear_s"] = b.disappear_s;
    obstacles.push_back(o);
  }
  root["world"]["obstacles"] = obstacles;
}

void only_front_scanner(YAML::Node& root) {
  YAML::Node one(YAML::NodeType::Sequence);
  one.push_back(root["drivers"]["range_scanners"][0]);
  root["drivers"]["range_scanners"] = one;
}

void startup_goto(YAML::Node& root, double target_m) {
  root["startup"]["goto_m"] = target_m;
}

dds::CommandRecord command(dds::CommandKind kind, std::uint32_t seq, double target = 0.0) {
  dds::CommandRecord c;
  c.kind = kind;
  c.sequence = seq;
  c.target_m = target;
  dds::set_text(c.sender, "operator-3");
  return c;
}

/// The verdict of command `seq` ("" when none yet); `applied` says which.
std::string verdict(const LoopRig& rig, std::uint32_t seq, bool* applied = nullptr) {
  for (const dds::EventRecord& e : rig.events()) {
    if (e.command_sequence != seq) continue;
    if (e.kind == dds::EventKind::kCommandApplied || e.kind == dds::EventKind::kCommandRefused) {
      if (applied != nullptr) *applied = e.kind == dds::EventKind::kCommandApplied;
      return e.reason;
    }
  }
  return "";
}

/// The payload's edges (expanded) in the world, from the true state.
double payload_min_x(LoopRig& rig) {
  const State& s = rig.truth();
  return s(kX) + rig.config().crane.rope_length_m * std::sin(s(kTheta)) - kHalfPayload;
}
double payload_max_x(LoopRig& rig) {
  const State& s = rig.truth();
  return s(kX) + rig.config().crane.rope_length_m * std::sin(s(kTheta)) + kHalfPayload;
}

/// A seed chosen at run time (printed; CRANED_TEST_SEED reruns it).
unsigned run_time_seed() {
  const char* env = std::getenv("CRANED_TEST_SEED");
  const unsigned seed = env != nullptr ? static_cast<unsigned>(std::strtoul(env, nullptr, 10))
                                       : std::random_device{}();
  std::printf("seed %u (CRANED_TEST_SEED=%u reruns it)\n", seed, seed);
  return seed;
}

bool holding_at_rest(const CycleRecord& r) {
  return r.mode == Mode::kHolding && r.at_rest;
}

// ------------------------------------------------------------ reverse travel
// The case: start at x = 2.0, a box from 0.4 to 0.8 m, GOTO 0. The
// rear scanner sees it; the crane brakes and holds before it.
TEST(Perception, ReverseTravelTowardsABoxBrakesInTimeAndHolds) {
  LoopRig rig([](YAML::Node& root) {
    set_world(root, 2.0, {Box{0.6}});
    startup_goto(root, 0.0);
  });
  double closest_m = 1e9;
  bool braked = false;
  for (int i = 0; i < 800 && !(rig.records().size() > 0 && holding_at_rest(rig.records().back()));
       ++i) {
    rig.step();
    const CycleRecord& r = rig.records().back();
    EXPECT_EQ(r.fault_flags, 0u) << "t=" << r.t_s;
    braked |= r.braking_started;
    closest_m = std::min(closest_m, payload_min_x(rig) - 0.8);
  }
  const CycleRecord& r = rig.records().back();
  ASSERT_TRUE(braked);
  EXPECT_TRUE(holding_at_rest(r)) << "mode " << safety::to_string(r.mode);
  EXPECT_EQ(r.brake_reason, static_cast<std::uint32_t>(safety::BrakeReason::kObstacle));
  EXPECT_GT(closest_m, 0.0) << "the payload reached into the box";
  EXPECT_LT(rig.truth()(kX), 2.0 - 0.3) << "it did travel";
  EXPECT_TRUE(r.obstacle_present);
  EXPECT_NEAR(r.obstacle_distance_m, r.x_m - 0.8, 0.02);  // along -x
  // The per-side fields of the cycle record (CSV, DDS State, MCAP): the
  // obstacle is the -x corridor's, both corridors covered, +x clear.
  EXPECT_EQ(r.obstacle_side, 1u);
  EXPECT_TRUE(r.minus_x_obstacle_present);
  EXPECT_EQ(r.minus_x_obstacle_distance_m, r.obstacle_distance_m);
  EXPECT_EQ(r.minus_x_obstacle_velocity_mps, r.obstacle_velocity_mps);
  EXPECT_TRUE(r.minus_x_covered);
  EXPECT_TRUE(r.plus_x_covered);
  EXPECT_FALSE(r.plus_x_obstacle_present);
  const dds::StateRecord& s = rig.states().back();
  EXPECT_TRUE(s.minus_x_obstacle_present);
  EXPECT_EQ(s.minus_x_obstacle_distance_m, r.minus_x_obstacle_distance_m);
  std::printf("reverse: holds with the payload %.3f m before the box\n", closest_m);
  record_fault_row("obstacle in the way of reverse (-x) travel",
                   "rear scanner: the -x corridor, watched as the side of the target",
                   "braking controller when d <= L (zone computed in the -x frame)",
                   "HOLDING before the obstacle",
                   "Perception.ReverseTravelTowardsABoxBrakesInTimeAndHolds");
}

TEST(Perception, WithOnlyAForwardScannerReverseMotionIsRefusedWithTheReason) {
  LoopRig rig([](YAML::Node& root) {
    only_front_scanner(root);
    set_world(root, 2.0, {Box{0.6}});
    root["startup"].remove("goto_m");  // armed, no move
  });
  for (int i = 0; i < 5; ++i) rig.step();
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 1, 0.0)));
  for (int i = 0; i < 20; ++i) rig.step();
  bool applied = true;
  EXPECT_THAT(
      verdict(rig, 1, &applied),
      ::testing::HasSubstr("GOTO refused: no usable scanner covers the corridor towards -x"));
  EXPECT_FALSE(applied);
  EXPECT_EQ(rig.loop().mode(), Mode::kIdle);
  EXPECT_NEAR(rig.truth()(kX), 2.0, 1e-3);
  // Forward is covered.
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 2, 2.5)));
  rig.step();
  EXPECT_EQ(verdict(rig, 2, &applied), "GOTO target_m = 2.5 m applied");
  EXPECT_TRUE(applied);
  EXPECT_EQ(rig.loop().mode(), Mode::kMoving);
  record_fault_row("GOTO towards a direction no scanner covers",
                   "coverage check: the corridor's sample points out to look_ahead_m are in no "
                   "usable scanner's field of view",
                   "GOTO refused: no usable scanner covers the corridor towards -x",
                   "unchanged (IDLE), no motion",
                   "Perception.WithOnlyAForwardScannerReverseMotionIsRefusedWithTheReason");
}

// A person steps in behind the reversing crane, ~1 m behind it.
TEST(Perception, APersonSteppingInBehindAReversingCraneIsBrakedFor) {
  LoopRig rig([](YAML::Node& root) {
    set_world(root, 2.8, {});
    startup_goto(root, -0.4);
  });
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.x_m < 1.9; }, 400));
  ASSERT_EQ(rig.loop().mode(), Mode::kMoving);
  world::Obstacle person;
  person.shape = world::Obstacle::Shape::kBox;
  person.x_m = rig.truth()(kX) - 1.0 - 0.2;  // its face towards the crane 1 m behind the trolley
  person.appear_s = drivers::to_seconds(rig.now());
  const double face_m = person.x_m + 0.2;
  rig.system().world->add_obstacle(person);
  double closest_m = 1e9;
  bool braked = false;
  for (int i = 0; i < 400 && !holding_at_rest(rig.records().back()); ++i) {
    rig.step();
    braked |= rig.records().back().braking_started;
    closest_m = std::min(closest_m, payload_min_x(rig) - face_m);
  }
  EXPECT_TRUE(braked);
  EXPECT_TRUE(holding_at_rest(rig.records().back()));
  EXPECT_GT(closest_m, 0.0);
  std::printf("stepping in behind: holds %.3f m before the person\n", closest_m);
  record_fault_row("person stepping in behind a reversing crane",
                   "rear scanner, -x corridor (both corridors tracked every scan)",
                   "braking controller when d <= L", "HOLDING before the person",
                   "Perception.APersonSteppingInBehindAReversingCraneIsBrakedFor");
}

// The rear scanner dies while the crane reverses: its coverage is gone, the
// crane brakes (BrakeReason::kUncovered) and holds; no loop fault (the front
// scanner is fine); moving away (+x) is allowed, towards -x refused.
TEST(Perception, AScannerDyingDuringReverseTravelStopsTheCraneAndOnlyTheCoveredWayIsOpen) {
  LoopRig rig([](YAML::Node& root) {
    set_world(root, 2.5, {});
    startup_goto(root, 0.0);
  });
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps < -0.1; }, 400));
  rig.lidar(1).inject_fault(drivers::sim::SensorFault::kStale);
  const int limit = rig.config().loop.staleness.range_scanner.max_stale_cycles;
  ASSERT_TRUE(
      rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kBraking; }, limit + 5));
  EXPECT_EQ(rig.records().back().brake_reason,
            static_cast<std::uint32_t>(safety::BrakeReason::kUncovered));
  bool event = false;
  for (const auto& e : rig.events()) {
    event |= e.kind == dds::EventKind::kBrakeDecision &&
             std::string(e.reason).find("no usable scanner covers") != std::string::npos;
  }
  EXPECT_TRUE(event);
  ASSERT_TRUE(rig.step_until(holding_at_rest, 400));
  for (const CycleRecord& r : rig.records()) EXPECT_EQ(r.fault_flags, 0u) << "t=" << r.t_s;
  EXPECT_FALSE(rig.records().back().minus_x_covered) << "the record says which side is blind";
  EXPECT_TRUE(rig.records().back().plus_x_covered);
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 1, 0.0)));
  rig.step();
  bool applied = true;
  EXPECT_THAT(verdict(rig, 1, &applied),
              ::testing::HasSubstr("no usable scanner covers the corridor towards -x"));
  EXPECT_FALSE(applied);
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kResume, 2)));
  rig.step();
  EXPECT_THAT(verdict(rig, 2, &applied),
              ::testing::HasSubstr("RESUME refused: no usable scanner covers the corridor "
                                   "towards -x"));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 3, 2.5)));
  rig.step();
  EXPECT_EQ(verdict(rig, 3, &applied), "GOTO target_m = 2.5 m applied");
  EXPECT_TRUE(applied);
  EXPECT_EQ(rig.loop().mode(), Mode::kMoving);
  record_fault_row(
      "one of two scanners stale or blind during travel towards its side",
      "its freshness monitor trips (max_stale_cycles): its coverage is removed",
      "braking controller (BrakeReason uncovered, event \"no usable scanner covers "
      "the direction of travel\"); no loop fault",
      "HOLDING; GOTO/RESUME towards that side refused, away accepted",
      "Perception.AScannerDyingDuringReverseTravelStopsTheCraneAndOnlyTheCoveredWayIsOpen");
}

TEST(Perception, TheOnlyScannerDyingIsALoopFault) {
  LoopRig rig([](YAML::Node& root) { only_front_scanner(root); });
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.v_mps > 0.1; }, 200));
  rig.lidar(0).inject_fault(drivers::sim::SensorFault::kStale);
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kFault; }, 20));
  EXPECT_NE(rig.records().back().fault_flags & kFaultScannerStale, 0u);
}

// ------------------------------------------------------------- long holds
// Randomised: a person (box or circle, size, lateral offset, distance) ahead
// with noisy scanners; the crane brakes, then holds for a simulated minute
// with auto_resume on. The person is reported in every cycle of the hold,
// standing still, and the crane never restarts towards them.
TEST(Perception, ALongHoldInFrontOfAPersonKeepsThePersonTrackedAndTheCraneHeld) {
  const char* env = std::getenv("CRANED_TEST_SEED");
  const unsigned seed =
      env != nullptr ? static_cast<unsigned>(std::strtoul(env, nullptr, 10)) : 10u;
  std::printf("seed %u (CRANED_TEST_SEED)\n", seed);
  std::mt19937 rng(seed);
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(rng);
  };
  for (int trial = 0; trial < 3; ++trial) {
    Box b{0.0};
    b.circle = rng() % 2 == 0;
    b.width_m = uniform(0.2, 0.6);
    b.length_m = uniform(0.2, 0.6);
    b.y_m = uniform(-0.1, 0.1);
    const double face = uniform(0.8, 2.0);
    b.x_m = face + 0.5 * (b.circle ? b.width_m : b.length_m);
    const double noise = uniform(0.001, 0.01);
    const double drive_noise = uniform(1e-4, 1e-3);
    LoopRig rig([&](YAML::Node& root) {
      set_world(root, 0.0, {b});
      startup_goto(root, 2.9);
      root["supervisor"]["auto_resume"] = true;
      for (YAML::Node s : root["drivers"]["range_scanners"]) {
        s["parameters"]["range_noise_std_m"] = noise;
        s["parameters"]["seed"] = static_cast<int>(rng() % 1000);
      }
      root["drivers"]["trolley_drive"]["parameters"]["velocity_noise_std_mps"] = drive_noise;
    });
    SCOPED_TRACE("trial " + std::to_string(trial) + ": " + (b.circle ? "circle" : "box") +
                 " face " + std::to_string(face) + " m, y " + std::to_string(b.y_m) + ", noise " +
                 std::to_string(noise));
    ASSERT_TRUE(rig.step_until(holding_at_rest, 800));
    int absent = 0, moving = 0;
    double worst_v = 0.0, sum_v = 0.0;
    // The tracker's steady velocity noise for this range noise (alpha-beta
    // filter, one update per scan): sigma_v^2 = (sigma / T)^2 2 beta^2 /
    // (alpha (4 - 2 alpha - beta)).
    const safety::TrackerSettings& k = rig.config().safety.safe_distance.tracker;
    const double scan_s = 0.04;
    const double sigma_v =
        noise / scan_s *
        std::sqrt(2.0 * k.beta * k.beta / (k.alpha * (4.0 - 2.0 * k.alpha - k.beta)));
    for (int i = 0; i < 1200; ++i) {  // 60 s
      rig.step();
      const CycleRecord& r = rig.records().back();
      absent += !r.obstacle_present;
      moving += r.mode != Mode::kHolding;
      if (r.obstacle_present) worst_v = std::max(worst_v, std::abs(r.obstacle_velocity_mps));
      sum_v += r.obstacle_velocity_mps;
      if (i % 100 == 0) {
        ASSERT_TRUE(rig.channels().commands.try_push(
            command(dds::CommandKind::kResume, static_cast<std::uint32_t>(i + 1))));
      }
    }
    EXPECT_EQ(absent, 0) << "cycles without the person";
    EXPECT_EQ(moving, 0) << "cycles not holding";
    EXPECT_LT(worst_v, 5.0 * sigma_v + 0.002) << "the standing person seemed to move";
    EXPECT_LT(std::abs(sum_v / 1200.0), 0.003) << "a bias in the standing person's velocity";
    EXPECT_LT(payload_max_x(rig), face);
    bool applied = true;
    EXPECT_THAT(verdict(rig, 1, &applied),
                ::testing::HasSubstr("RESUME refused: corridor clear for 0.00 s of 2.00 s"));
    EXPECT_FALSE(applied);
    record_fault_row("long hold in front of a standing person (speed noise, sensor noise)",
                     "both corridors tracked every scan, whatever the speed's sign",
                     "RESUME refused (corridor clear for 0 s of clear_time_s), auto_resume waits",
                     "HOLDING, the person reported in every cycle",
                     "Perception.ALongHoldInFrontOfAPersonKeepsThePersonTrackedAndTheCraneHeld");
    std::printf(
        "trial %d: %s face %.2f m, noise %.4f m: hold 60 s, |v| <= %.4f m/s "
        "(sigma_v %.4f), mean %+.5f m/s\n",
        trial, b.circle ? "circle" : "box", face, noise, worst_v, sigma_v, sum_v / 1200.0);
  }
}

// ------------------------------------------------------------ reappearance
// A standing person who is unseen for a while (occluded: the box leaves the
// world and an identical one comes back at the same place) and seen again
// is not read as moving: not while the crane holds in front of them (with
// auto_resume on: the gaps are shorter than clear_time_s, so it never
// restarts), and not while the crane still travels towards them. Run-time
// seed (printed; CRANED_TEST_SEED reruns it), random sizes, shapes, places,
// gaps and range noise (the tracker's range_noise_m set to it, as an
// integrator configures the scanner's noise).
TEST(Perception, AStandingPersonWhoReappearsIsNotReadAsMovingWhileTravellingOrHolding) {
  std::mt19937 rng(run_time_seed());
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(rng);
  };
  for (int trial = 0; trial < 3; ++trial) {
    const bool circle = rng() % 2 == 0;
    const double width = uniform(0.2, 0.6), length = uniform(0.2, 0.6), y = uniform(-0.1, 0.1);
    const double face = uniform(1.6, 2.6);
    const double centre = face + 0.5 * (circle ? width : length);
    const double noise = uniform(0.001, 0.006);
    // Gaps: one while travelling (at 0.6-1.2 s), then six while holding.
    std::vector<std::pair<double, double>> gaps;
    gaps.emplace_back(uniform(0.6, 1.2), uniform(0.3, 0.8));
    double t_gap = 14.0;
    for (int g = 0; g < 6; ++g) {
      gaps.emplace_back(t_gap, uniform(0.3, 1.5));
      t_gap += 3.0;
    }
    std::vector<Box> boxes;
    double appear = 0.0;
    for (const auto& [from, len] : gaps) {
      boxes.push_back(Box{centre, y, length, width, circle, appear, from});
      appear = from + len;
    }
    boxes.push_back(Box{centre, y, length, width, circle, appear, -1.0});
    LoopRig rig([&](YAML::Node& root) {
      set_world(root, 0.0, boxes);
      startup_goto(root, 2.9);
      root["supervisor"]["auto_resume"] = true;
      for (YAML::Node s : root["drivers"]["range_scanners"]) {
        s["parameters"]["range_noise_std_m"] = noise;
        s["parameters"]["seed"] = static_cast<int>(rng() % 1000);
      }
      root["safe_distance"]["tracker"]["range_noise_m"] = noise;
    });
    SCOPED_TRACE("trial " + std::to_string(trial) + ": " + (circle ? "circle" : "box") + " face " +
                 std::to_string(face) + " m, y " + std::to_string(y) + ", noise " +
                 std::to_string(noise) + ", first gap " + std::to_string(gaps[0].first) + " s");
    const safety::TrackerSettings& k = rig.config().safety.safe_distance.tracker;
    // The filter's largest steady velocity noise (obstacle_tracker_test.cpp)
    // at the scanner's 25 Hz, with the margin of a seed-independent test.
    constexpr double kScan = 0.04, kNSteady = 8.0;
    const double ls = noise * std::sqrt(12.0 * (kNSteady - 1.0) / (kNSteady * (kNSteady + 1.0))) /
                      ((kNSteady - 1.0) * kScan);
    const double ab = noise / kScan *
                      std::sqrt(2.0 * k.beta * k.beta / (k.alpha * (4.0 - 2.0 * k.alpha - k.beta)));
    const double bound = 6.0 * std::max(ls, ab) + 0.005;
    double worst_travel = 0.0, worst_hold = 0.0;
    int seen_after_gaps = 0, restarts_while_holding = 0;
    bool holding = false;
    for (int i = 0; i < 720; ++i) {  // 36 s
      rig.step();
      const CycleRecord& r = rig.records().back();
      EXPECT_EQ(r.fault_flags, 0u) << "t=" << r.t_s;
      holding |= holding_at_rest(r);
      if (holding) {
        restarts_while_holding += r.mode == Mode::kMoving;
      }
      if (!r.obstacle_present || r.mode == Mode::kBraking) continue;
      bool after_gap = false;
      for (const auto& [from, len] : gaps)
        after_gap |= r.t_s >= from + len && r.t_s < from + len + 1.0;
      if (!after_gap) continue;
      ++seen_after_gaps;
      double& worst = holding ? worst_hold : worst_travel;
      worst = std::max(worst, std::abs(r.obstacle_velocity_mps));
    }
    EXPECT_TRUE(holding);
    EXPECT_EQ(restarts_while_holding, 0) << "a gap shorter than clear_time_s restarted the crane";
    EXPECT_GT(seen_after_gaps, 40);
    EXPECT_LT(worst_travel, bound) << "travelling: the reappearing person seemed to walk";
    EXPECT_LT(worst_hold, bound) << "holding: the reappearing person seemed to walk";
    EXPECT_LT(payload_max_x(rig), face);
    std::printf(
        "trial %d: %s face %.2f m, noise %.4f m: after a gap |v| <= %.4f m/s travelling, "
        "%.4f m/s holding (bound %.4f)\n",
        trial, circle ? "circle" : "box", face, noise, worst_travel, worst_hold, bound);
  }
  record_fault_row(
      "a standing person unseen for a while (occluded, out of range, dropped scans) "
      "and seen again",
      "the track restarts; its velocity is reported only when significant against "
      "the noise until the filter has settled (tracker.range_noise_m)",
      "no false approach/recession: the zone is that of a standing person",
      "unchanged (travel, or HOLDING; a gap shorter than clear_time_s never resumes)",
      "Perception.AStandingPersonWhoReappearsIsNotReadAsMovingWhileTravellingOrHolding");
}

// ------------------------------------------------------------ fusion
// Two scanners look ahead (+x) from different mounts at different periods,
// so their scans carry different stamps and see the person from different
// places; a third looks back. The person ahead is one track: seen in every
// cycle from the first detection, never restarted or gated, at the true
// distance; and when the scanner with the nearer view freezes (repeats its
// last scan until its monitor trips) the other one's newer scans carry the
// track on.
namespace {
void two_forward_scanners(YAML::Node& root, double period2_s, double y2_m) {
  YAML::Node second = YAML::Clone(root["drivers"]["range_scanners"][0]);
  second["name"] = "front-2";
  second["mount"]["x_offset_m"] = 0.12;
  second["mount"]["y_offset_m"] = y2_m;
  second["mount"]["yaw_rad"] = -0.15 * (y2_m > 0.0 ? 1.0 : -1.0);
  second["parameters"]["scan_period_s"] = period2_s;
  second["parameters"]["seed"] = 11;
  root["drivers"]["range_scanners"].push_back(second);
}
}  // namespace

TEST(Perception, TwoScannersWithOffsetStampsSeeingTheSamePersonGiveOneSteadyTrack) {
  std::mt19937 rng(run_time_seed());
  auto uniform = [&](double lo, double hi) {
    return std::uniform_real_distribution<>(lo, hi)(rng);
  };
  for (int trial = 0; trial < 4; ++trial) {
    const double period2 = uniform(0.025, 0.07), y2 = uniform(-0.3, 0.3);
    const double face = uniform(1.4, 2.6), width = uniform(0.25, 0.5);
    const bool freeze = trial % 2 == 1;
    LoopRig rig([&](YAML::Node& root) {
      set_world(root, 0.0, {Box{face + 0.2, uniform(-0.05, 0.05), 0.4, width}});
      startup_goto(root, 2.9);
      two_forward_scanners(root, period2, y2);
      root["drivers"]["range_scanners"][0]["parameters"]["latency_s"] = uniform(0.0, 0.03);
    });
    SCOPED_TRACE("trial " + std::to_string(trial) + ": period2 " + std::to_string(period2) +
                 " y2 " + std::to_string(y2) + " face " + std::to_string(face) +
                 (freeze ? " (front freezes)" : ""));
    ASSERT_EQ(rig.system().range_scanners.size(), 3u);
    bool seen = false, frozen = false;
    int gated = 0, absent = 0, cycles = 0;
    double worst_error = 0.0, worst_v = 0.0, last_d = 0.0;
    int held_cycles = 0;
    for (int i = 0; i < 1000 && held_cycles < 100; ++i) {
      rig.step();
      const CycleRecord& r = rig.records().back();
      EXPECT_EQ(r.fault_flags, 0u) << "t=" << r.t_s;
      held_cycles += r.mode == Mode::kHolding;
      if (freeze && !frozen && seen && r.t_s > 1.0) {
        rig.lidar(0).inject_fault(drivers::sim::SensorFault::kStale);
        frozen = true;
      }
      if (!seen && r.obstacle_present) seen = true;
      if (!seen) continue;
      ++cycles;
      absent += !r.obstacle_present;
      gated += r.obstacle_gated;
      if (!r.obstacle_present) continue;
      worst_error = std::max(worst_error, std::abs(r.obstacle_distance_m - (face - r.true_x_m)));
      if (r.mode == Mode::kHolding) worst_v = std::max(worst_v, std::abs(r.obstacle_velocity_mps));
      if (cycles > 1) {
        EXPECT_LT(std::abs(r.obstacle_distance_m - last_d), 0.3 * 0.05 + 0.02) << "t=" << r.t_s;
      }
      last_d = r.obstacle_distance_m;
    }
    ASSERT_TRUE(seen);
    EXPECT_EQ(rig.records().back().mode, Mode::kHolding);
    EXPECT_EQ(absent, 0) << "cycles without the person";
    EXPECT_EQ(gated, 0) << "cycles whose fused measurement was rejected as a jump";
    EXPECT_LT(worst_error, 0.03) << "the fused distance against the truth";
    EXPECT_LT(worst_v, 0.05) << "the standing person seemed to move";
    EXPECT_LT(payload_max_x(rig), face);
    std::printf(
        "trial %d: period2 %.3f s y2 %+.2f m%s: worst distance error %.4f m, |v| %.4f m/s\n", trial,
        period2, y2, freeze ? " front frozen" : "", worst_error, worst_v);
  }
}

// --------------------------------------------------- leaving HOLDING
TEST(Perception, AGotoWhileHoldingIsAcceptedAwayFromThePersonAndRefusedTowardsThem) {
  LoopRig rig;  // the paper's scenario: the person at 1.2 m, GOTO 1.8
  ASSERT_TRUE(rig.step_until(holding_at_rest, 800));
  for (int i = 0; i < 50; ++i) rig.step();  // the -x corridor has been clear all along
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 1, 2.5)));
  rig.step();
  bool applied = true;
  EXPECT_THAT(verdict(rig, 1, &applied),
              ::testing::HasSubstr("GOTO refused: corridor clear for 0.00 s of 2.00 s"));
  EXPECT_FALSE(applied);
  EXPECT_EQ(rig.loop().mode(), Mode::kHolding);
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kGoto, 2, 0.0)));
  rig.step();
  EXPECT_EQ(verdict(rig, 2, &applied), "GOTO target_m = 0 m applied");
  EXPECT_TRUE(applied);
  EXPECT_EQ(rig.loop().mode(), Mode::kMoving);
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.mode == Mode::kIdle; }, 600));
  EXPECT_NEAR(rig.truth()(kX), 0.0, 0.01);
}

TEST(Perception, ResumeIsAcceptedOnlyAfterThePersonHasBeenGoneForTheClearTime) {
  LoopRig rig([](YAML::Node& root) {
    set_world(root, 0.0, {Box{1.4, 0.0, 0.4, 0.4, false, 0.0, 8.0}});
  });
  ASSERT_TRUE(rig.step_until(holding_at_rest, 160));  // before 8 s
  ASSERT_TRUE(rig.step_until([](const CycleRecord& r) { return r.t_s >= 8.0 + 1.0; }, 400));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kResume, 1)));
  rig.step();
  bool applied = true;
  EXPECT_THAT(verdict(rig, 1, &applied),
              ::testing::HasSubstr("RESUME refused: corridor clear for 0."));
  EXPECT_FALSE(applied);
  const double clear_time = rig.config().safety.supervisor.clear_time_s;
  ASSERT_TRUE(
      rig.step_until([&](const CycleRecord& r) { return r.t_s >= 8.0 + clear_time + 0.5; }, 400));
  ASSERT_TRUE(rig.channels().commands.try_push(command(dds::CommandKind::kResume, 2)));
  rig.step();
  EXPECT_THAT(verdict(rig, 2, &applied), ::testing::HasSubstr("applied"));
  EXPECT_TRUE(applied);
  EXPECT_EQ(rig.loop().mode(), Mode::kMoving);
}

}  // namespace
}  // namespace craned::daemon
