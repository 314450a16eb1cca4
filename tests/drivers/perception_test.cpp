// ObstacleDetector on scans from the simulated lidar (and a few edited by
// hand): who is in the payload's corridor, how far, and when the scan cannot
// be trusted.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "craned/drivers/sim/lidar.hpp"
#include "craned/perception/obstacle_detector.hpp"
#include "sim_helpers.hpp"

namespace craned::perception {
namespace {

using drivers::RangeScan;
using drivers::TimeNs;
using drivers::sim::SimLidar;
using drivers::sim::SimWorld;
using drivers::test::configure;
using drivers::test::kMs;
using drivers::test::make_world;
using drivers::test::paper_crane;
using drivers::test::yaml;

constexpr double kPi = std::numbers::pi;
// The paper's payload: w = h = 0.1 m, K = 0.8. Corridor half-width 0.09 + 0.1 margin = 0.19 m.
const PayloadEnvelope kPayload{0.1, 0.1, 0.8};
constexpr const char* kHall = "hall: {x_min_m: -2.0, x_max_m: 12.0, y_min_m: -3.0, y_max_m: 3.0}\n";
constexpr const char* kFront =
    "angle_min_rad: -1.5707963267948966\nangle_max_rad: 1.5707963267948966\n"
    "angle_step_rad: 0.008726646259971648\n";
constexpr const char* kAllRound =
    "angle_min_rad: -3.141592653589793\nangle_max_rad: 3.1328660073298216\n"
    "angle_step_rad: 0.008726646259971648\n";
constexpr int kAhead = 180;  // kFront's beam straight ahead

std::string person(double x, double y, double width = 0.4) {
  return "  - {shape: circle, x_m: " + std::to_string(x) + ", y_m: " + std::to_string(y) +
         ", width_m: " + std::to_string(width) + "}\n";
}

// One scan of `world_yaml` by a lidar configured with `lidar_yaml`, mounted at `mount`.
RangeScan take_scan(const std::string& world_yaml, const std::string& lidar_yaml, TimeNs t = 0,
                    const drivers::ScannerMount& mount = {}) {
  auto world = make_world(world_yaml);
  SimLidar lidar(world);
  configure(lidar, lidar_yaml);
  lidar.set_mount(mount);
  EXPECT_TRUE(lidar.activate(0).ok);
  RangeScan s;
  EXPECT_TRUE(lidar.read(t, s));
  return s;
}

ObstacleDetector detector(const std::string& text = "{}", const drivers::ScannerMount& mount = {}) {
  auto r = yaml(text);
  ObstacleDetectorConfig c = read_obstacle_detector_config(r);
  c.mount = mount;  // the daemon's copy of drivers.range_scanners[i].mount
  return ObstacleDetector(paper_crane(), kPayload, c);
}

TEST(ObstacleDetector, CorridorFollowsThePayloadAndTheDirection) {
  auto d = detector("lateral_margin_m: 0.1\nlook_ahead_m: 8");
  auto c = d.corridor(0.0, +1);
  EXPECT_NEAR(c.half_width_m, 0.19, 1e-12);
  EXPECT_NEAR(c.s_rear_m, -0.09, 1e-12);
  EXPECT_NEAR(c.s_front_m, 8.0, 1e-12);
  // Payload swung back (theta < 0) while going forward: the rear edge moves back.
  EXPECT_NEAR(d.corridor(-0.1, +1).s_rear_m, 1.6 * std::sin(-0.1) - 0.09, 1e-12);
  // Going backwards, the same swing is ahead of the payload's travel.
  EXPECT_NEAR(d.corridor(-0.1, -1).s_rear_m, 1.6 * std::sin(0.1) - 0.09, 1e-12);
}

TEST(ObstacleDetector, APersonAheadIsSeenAtItsNearestPoint) {
  const RangeScan s = take_scan(std::string(kHall) + "obstacles:\n" + person(1.2, 0.0), kFront);
  auto d = detector();
  const ObstacleDetection m = d.detect(s, 0.0, +1);
  EXPECT_TRUE(m.present);
  EXPECT_FALSE(m.degraded);
  EXPECT_NEAR(m.distance_m, 1.0, 0.005);
  EXPECT_NEAR(m.lateral_m, 0.0, 0.01);
  EXPECT_GT(m.points, 20);
  EXPECT_GT(m.width_m, 0.3);  // the visible arc of a 0.4 m person
  EXPECT_LT(m.width_m, 0.41);
  EXPECT_EQ(m.stamp_ns, s.header.stamp_ns);
  EXPECT_EQ(m.sequence, s.header.sequence);
}

TEST(ObstacleDetector, NothingInTheCorridorIsClearOnlyWhenTheCorridorWasSeen) {
  auto d = detector();
  const ObstacleDetection in_hall = d.detect(take_scan(kHall, kFront), 0.0, +1);
  EXPECT_FALSE(in_hall.present);
  EXPECT_FALSE(in_hall.degraded);
  EXPECT_GT(in_hall.corridor_beams, 300);
  // Open space, nothing within range: every beam is "no echo". Not clear: degraded.
  const ObstacleDetection open = d.detect(take_scan("{}", kFront), 0.0, +1);
  EXPECT_FALSE(open.present);
  EXPECT_TRUE(open.degraded);
  EXPECT_EQ(open.blind_beams, open.corridor_beams);
}

TEST(ObstacleDetector, APersonAtTheCorridorsEdgeIsSeen) {
  auto d = detector();
  // Centre 0.38 m to the side, radius 0.2: 1 cm of the person inside the 0.19 m half-width,
  // one or two returns; the rest of the person is outside.
  const ObstacleDetection edge =
      d.detect(take_scan(std::string(kHall) + "obstacles:\n" + person(1.2, 0.38), kFront), 0.0, +1);
  EXPECT_TRUE(edge.present);
  EXPECT_LE(std::abs(edge.lateral_m), 0.19 + 1e-6);
  EXPECT_GT(edge.distance_m, 1.0);
  EXPECT_LT(edge.distance_m, 1.2);
  // The same on the other side.
  EXPECT_TRUE(
      d.detect(take_scan(std::string(kHall) + "obstacles:\n" + person(2.0, -0.34), kFront), 0.0, +1)
          .present);
  // 5 cm clear of the corridor: not an obstacle for this crane.
  EXPECT_FALSE(
      d.detect(take_scan(std::string(kHall) + "obstacles:\n" + person(1.2, 0.44), kFront), 0.0, +1)
          .present);
}

TEST(ObstacleDetector, AFarPersonSeenByOneBeamIsNotFilteredOut) {
  const std::string world =
      "hall: {x_min_m: -2.0, x_max_m: 25.0, y_min_m: -3.0, y_max_m: 3.0}\nobstacles:\n" +
      person(15.0, 0.0, 0.3);
  // A coarse scanner: 1 degree between beams, 26 cm apart at 15 m.
  const std::string lidar =
      "angle_min_rad: -1.5707963267948966\nangle_max_rad: 1.5707963267948966\n"
      "angle_step_rad: 0.017453292519943295\nrange_max_m: 30\n";
  auto d = detector("look_ahead_m: 20");
  const ObstacleDetection m = d.detect(take_scan(world, lidar), 0.0, +1);
  EXPECT_TRUE(m.present);
  EXPECT_EQ(m.points, 1);  // the case that matters: a single return
  EXPECT_NEAR(m.distance_m, 14.85, 0.01);
}

TEST(ObstacleDetector, ALoneSpuriousReturnNearbyIsFilteredButAPersonThereIsNot) {
  auto d = detector();
  RangeScan s = take_scan(kHall, kFront);
  s.range_m[kAhead] = 2.0f;  // dust: one return in the corridor, its neighbours see the far wall
  const ObstacleDetection spurious = d.detect(s, 0.0, +1);
  EXPECT_FALSE(spurious.present);
  EXPECT_EQ(spurious.clusters, 1);
  EXPECT_EQ(spurious.rejected_clusters, 1);
  // A thin pole at the same place is hit by several beams and is kept.
  const ObstacleDetection pole = d.detect(
      take_scan(std::string(kHall) + "obstacles:\n" + person(2.05, 0.0, 0.1), kFront), 0.0, +1);
  EXPECT_TRUE(pole.present);
  EXPECT_NEAR(pole.distance_m, 2.0, 0.005);
}

TEST(ObstacleDetector, ReturnsBeyondRangeOrTooCloseAreIgnoredAndCountAsBlind) {
  auto d = detector();
  RangeScan s = take_scan(kHall, std::string(kFront) + "range_max_m: 20\nrange_min_m: 0.1");
  const int blind_before = d.detect(s, 0.0, +1).blind_beams;
  for (int i = kAhead - 3; i <= kAhead + 3; ++i) s.range_m[i] = 25.0f;  // beyond range_max_m
  s.range_m[kAhead + 10] = 0.05f;                                       // below range_min_m
  const ObstacleDetection m = d.detect(s, 0.0, +1);
  EXPECT_FALSE(m.present);
  EXPECT_EQ(m.blind_beams, blind_before + 8);
}

TEST(ObstacleDetector, TooManyMissingReturnsDegradeTheScanButNeverHideAPerson) {
  auto d = detector("max_blind_fraction: 0.2");
  const std::string world = std::string(kHall) + "obstacles:\n" + person(1.2, 0.0);
  for (double dropout : {0.05, 0.3, 0.6}) {
    for (int k = 0; k < 10; ++k) {
      const RangeScan s =
          take_scan(world, std::string(kFront) + "dropout_probability: " + std::to_string(dropout),
                    k * 40 * kMs);
      const ObstacleDetection m = d.detect(s, 0.0, +1);
      EXPECT_TRUE(m.present) << "dropout " << dropout << " scan " << k;
      EXPECT_NEAR(m.distance_m, 1.0, 0.01);
      EXPECT_EQ(m.degraded, dropout > 0.2) << "dropout " << dropout << " scan " << k << ": "
                                           << m.blind_beams << " of " << m.corridor_beams;
    }
  }
}

TEST(ObstacleDetector, AnInvalidScanIsDegraded) {
  auto d = detector();
  RangeScan s = take_scan(std::string(kHall) + "obstacles:\n" + person(1.2, 0.0), kFront);
  s.header.valid = false;
  EXPECT_TRUE(d.detect(s, 0.0, +1).degraded);
  EXPECT_TRUE(d.detect(RangeScan{}, 0.0, +1).degraded);  // empty
}

TEST(ObstacleDetector, HandlesBothDirectionsOfTravel) {
  const RangeScan s = take_scan(std::string(kHall) + "obstacles:\n" + person(-1.2, 0.0), kAllRound);
  auto d = detector();
  const ObstacleDetection backwards = d.detect(s, 0.0, -1);
  EXPECT_TRUE(backwards.present);
  EXPECT_NEAR(backwards.distance_m, 1.0, 0.005);
  EXPECT_FALSE(d.detect(s, 0.0, +1).present);  // behind us when going forward
}

TEST(ObstacleDetector, AFullCircleScanIsJoinedAcrossItsSeam) {
  // The seam (first and last beam) points straight back, through the person.
  const RangeScan s = take_scan(std::string(kHall) + "obstacles:\n" + person(-1.2, 0.0), kAllRound);
  int on_person = 0;
  for (int i = 0; i < s.count; ++i) on_person += s.range_m[i] < 1.5f;
  ASSERT_LT(s.range_m[0], 1.5f);
  ASSERT_LT(s.range_m[s.count - 1], 1.5f);
  const ObstacleDetection m = detector().detect(s, 0.0, -1);
  EXPECT_EQ(m.points, on_person);
  EXPECT_EQ(m.clusters, 1);
}

TEST(ObstacleDetector, ASwungPayloadWidensTheCorridorBehind) {
  // A post 0.3 m behind the trolley, under the payload's path when it swings back.
  const RangeScan s =
      take_scan(std::string(kHall) + "obstacles:\n" + person(-0.35, 0.0, 0.1), kAllRound);
  auto d = detector();
  EXPECT_FALSE(d.detect(s, 0.0, +1).present);
  const ObstacleDetection swung = d.detect(s, -0.15, +1);  // payload 0.24 m behind the trolley
  EXPECT_TRUE(swung.present);
  // Its nearest point to the payload's rear edge (1.6 sin(-0.15) - 0.09 = -0.329 m): the
  // smallest s of its returns inside the corridor.
  EXPECT_LT(swung.distance_m, -0.30);
  EXPECT_GT(swung.distance_m, -0.33);
}

TEST(ObstacleDetector, UsesTheScannersMountingPose) {
  const std::string world =
      std::string(kHall) + "obstacles:\n" + person(1.2, 0.0) + person(-1.7, 0.0);
  const drivers::ScannerMount front_mount{0.3, 0.0, 0.0};
  const RangeScan ahead = take_scan(world, kFront, 0, front_mount);
  EXPECT_NEAR(ahead.range_m[kAhead], 0.7, 1e-5);
  EXPECT_NEAR(detector("{}", front_mount).detect(ahead, 0.0, +1).distance_m, 1.0, 0.005);
  EXPECT_NEAR(detector().detect(ahead, 0.0, +1).distance_m, 0.7, 0.005);  // a wrong pose shows

  // Mounted backwards at the rear of the trolley.
  const drivers::ScannerMount rear{-0.2, 0.0, 3.141592653589793};
  const RangeScan back = take_scan(world, kFront, 0, rear);
  const ObstacleDetection m = detector("{}", rear).detect(back, 0.0, -1);
  EXPECT_TRUE(m.present);
  EXPECT_NEAR(m.distance_m, 1.5, 0.005);
}

// Off the trolley's axis and turned: the person is found at the right place
// in crane coordinates, and coverage follows the field of view. From (0.2,
// 0.5) turned by -0.3 rad, the +-90 deg field ends at -107 deg: the
// corridor's near corner (s = 0.09, y = +0.19) lies at -109.5 deg, outside
// it (that one sample point only); from (-0.2, 0.5) every point is inside.
TEST(ObstacleDetector, AnOffsetTurnedScannerFindsThePersonAndCoversOnlyWhatItSees) {
  const std::string world = std::string(kHall) + "obstacles:\n" + person(2.2, 0.05);
  const drivers::ScannerMount ahead_right{0.2, 0.5, -0.3};
  const RangeScan s = take_scan(world, kFront, 0, ahead_right);
  auto d = detector("look_ahead_m: 4", ahead_right);
  const ObstacleDetection m = d.detect(s, 0.0, +1);
  ASSERT_TRUE(m.present);
  // The circle's nearest point: its front, x = 2.2 - 0.2 at y = 0.05.
  EXPECT_NEAR(m.distance_m, 2.0, 0.01);
  EXPECT_FALSE(m.degraded);
  const std::uint64_t near_corner = std::uint64_t{1} << (2 * kCoverageStations + 0);
  EXPECT_EQ(m.coverage_mask, kCoverageFull & ~near_corner);
  EXPECT_FALSE(ObstacleDetector::covered(m.coverage_mask));
  const drivers::ScannerMount behind_right{-0.2, 0.5, -0.3};
  const ObstacleDetection b = detector("look_ahead_m: 4", behind_right)
                                  .detect(take_scan(world, kFront, 0, behind_right), 0.0, +1);
  ASSERT_TRUE(b.present);
  EXPECT_NEAR(b.distance_m, 2.0, 0.01);
  EXPECT_TRUE(ObstacleDetector::covered(b.coverage_mask));
  // Two such scanners together: the OR of their masks covers.
  EXPECT_TRUE(ObstacleDetector::covered(m.coverage_mask | b.coverage_mask));
}

// A column beside the corridor, between an off-axis scanner and the
// corridor, stops the beams before they reach it: they are blind, the scan
// is degraded and covers nothing (never "clear"); without the column the
// same scanner covers. A person in the corridor it cannot see is not
// reported by it, so another scanner must cover (the loop ORs the masks of
// usable scans only).
TEST(ObstacleDetector, ABodyBlockingPartOfTheFieldOfViewRemovesItsCoverage) {
  const drivers::ScannerMount side{0.0, 0.6, 0.0};
  const std::string column = "  - {shape: circle, x_m: 0.5, y_m: 0.45, width_m: 0.2}\n";
  const std::string open = std::string(kHall) + "obstacles:\n" + person(3.0, 0.0);
  const std::string blocked = open + column;
  auto d = detector("look_ahead_m: 4", side);
  const ObstacleDetection free_view = d.detect(take_scan(open, kFront, 0, side), 0.0, +1);
  EXPECT_FALSE(free_view.degraded);
  EXPECT_TRUE(ObstacleDetector::covered(free_view.coverage_mask));
  EXPECT_TRUE(free_view.present);
  const ObstacleDetection hidden = d.detect(take_scan(blocked, kFront, 0, side), 0.0, +1);
  EXPECT_GT(hidden.blind_beams, 0);
  EXPECT_TRUE(hidden.degraded) << hidden.blind_beams << " of " << hidden.corridor_beams
                               << " corridor beams blind";
  EXPECT_EQ(hidden.coverage_mask, 0u);
  // The same column seen from the rail axis is beside the corridor and
  // blocks nothing of it.
  const ObstacleDetection axis =
      detector("look_ahead_m: 4").detect(take_scan(blocked, kFront), 0.0, +1);
  EXPECT_FALSE(axis.degraded);
  EXPECT_TRUE(ObstacleDetector::covered(axis.coverage_mask));
  ASSERT_TRUE(axis.present);
  EXPECT_NEAR(axis.distance_m, 2.8, 0.01);
}

TEST(ObstacleDetector, ReportsTheNearestObjectInTheCorridorOnly) {
  const std::string world = std::string(kHall) + "obstacles:\n" + person(3.0, 0.05) +
                            person(2.0, -0.1, 0.3) +
                            person(0.8, 1.0);  // the last one is beside the corridor
  const ObstacleDetection m = detector().detect(take_scan(world, kFront), 0.0, +1);
  EXPECT_TRUE(m.present);
  EXPECT_NEAR(m.distance_m, 1.85, 0.01);
  EXPECT_EQ(m.clusters, 2);
}

TEST(ObstacleDetector, FollowsAnApproachScanByScan) {
  auto world = make_world(std::string("initial_state: {v_mps: 0.2}\n") + kHall + "obstacles:\n" +
                          person(3.0, 0.0));
  SimLidar lidar(world);
  configure(lidar, std::string(kFront) + "scan_period_s: 0.05");
  ASSERT_TRUE(lidar.activate(0).ok);
  auto d = detector();
  RangeScan s;
  for (int k = 0; k < 40; ++k) {
    ASSERT_TRUE(lidar.read(k * 50 * kMs, s));
    const ObstacleDetection m = d.detect(s, 0.0, +1);
    ASSERT_TRUE(m.present);
    EXPECT_NEAR(m.distance_m, 2.8 - 0.2 * 0.05 * k, 0.005) << k;
  }
}

TEST(ObstacleDetectorConfig, RejectsBadParametersNamingTheKey) {
  auto key_of = [](const std::string& text) -> std::string {
    try {
      detector(text);
    } catch (const config::ConfigError& e) {
      return e.key_path();
    }
    return "(no error)";
  };
  EXPECT_EQ(key_of("look_ahead: 5"), "look_ahead");
  EXPECT_EQ(key_of("min_cluster_points: 0"), "min_cluster_points");
  EXPECT_EQ(key_of("max_blind_fraction: 1.5"), "max_blind_fraction");
  EXPECT_EQ(key_of("fusion_tolerance_m: -0.1"), "fusion_tolerance_m");
  EXPECT_EQ(key_of("look_ahead_m: 5\nlateral_margin_m: 0.2"), "(no error)");
  // The mounting pose is the scanner's (drivers.range_scanners[i].mount), never perception's.
  for (const char* key : drivers::kScannerMountKeys) {
    EXPECT_EQ(key_of(std::string(key) + ": 0.0"), key);
    try {
      detector(std::string(key) + ": 0.0");
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("configured once, as drivers.range_scanners[i].mount"),
                std::string::npos)
          << e.what();
    }
  }
  auto payload = yaml("width_m: 0.1\nheight_m: 0.1");
  EXPECT_THROW(read_payload_envelope(payload), config::ConfigError);  // expansion_k missing
}

}  // namespace
}  // namespace craned::perception
