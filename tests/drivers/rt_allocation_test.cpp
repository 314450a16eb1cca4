// The real-time calls of the sim drivers and of the perception allocate nothing.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "craned/drivers/sim/drive.hpp"
#include "craned/drivers/sim/encoder.hpp"
#include "craned/drivers/sim/lidar.hpp"
#include "craned/perception/obstacle_detector.hpp"
#include "sim_helpers.hpp"

namespace craned::drivers {
namespace {

using test::configure;
using test::kMs;

TEST(RealTimeCalls, AllocateNothing) {
  auto world = test::make_world(R"(
hall: {x_min_m: -2, x_max_m: 12, y_min_m: -3, y_max_m: 3}
initial_state: {theta_rad: 0.01}
obstacles:
  - {shape: circle, x_m: 3.0, y_m: 0.0, width_m: 0.4, vx_mps: -0.2}
  - {shape: box, x_m: 6.0, y_m: 1.0, width_m: 1.0}
)");
  sim::SimEncoder encoder(world);
  sim::SimLidar lidar(world);
  sim::SimDrive drive(world);
  configure(encoder, "latency_s: 0.02\nnoise_std_rad: 0.001");
  configure(lidar,
            "angle_min_rad: -3.14\nangle_max_rad: 3.14\nangle_step_rad: "
            "0.0044\ndropout_probability: 0.05\n"
            "range_noise_std_m: 0.01");
  configure(drive, "position_noise_std_m: 0.001");
  auto r = test::yaml("{}");
  perception::ObstacleDetector detector(test::paper_crane(), perception::PayloadEnvelope{}, r);
  ASSERT_TRUE(encoder.activate(0).ok);
  ASSERT_TRUE(lidar.activate(0).ok);
  ASSERT_TRUE(drive.activate(0).ok);
  RangeScan scan;
  int present = 0;
  std::size_t allocations = 0;
  for (int k = 1; k <= 200; ++k) {
    const TimeNs now = k * 50 * kMs;
    craned::testing::AllocationScope scope;
    const SwingSample s = encoder.read(now);
    const DriveFeedback fb = drive.read(now);
    if (lidar.read(now, scan)) present += detector.detect(scan, s.theta_rad, +1).present;
    drive.command_force(now, fb.velocity_mps < 0.1 ? 2.0 : 0.0);
    if (k == 150) drive.quick_stop(now);
    allocations += scope.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(present, 0);  // the loop did real work
}

}  // namespace
}  // namespace craned::drivers
