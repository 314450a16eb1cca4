// SimWorld with the hoist: the rope follows world.hoist within crane.hoist,
// the plant feels it (momentum with the rope's terms conserved with the
// power off; the swing excited by hoisting up), without a profile the rope is
// fixed, and the profile is read strictly.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "craned/drivers/sim/world.hpp"
#include "sim_helpers.hpp"

namespace craned::drivers::sim {
namespace {

using test::kMs;
using test::make_world;
using test::paper_crane;
using ::testing::HasSubstr;

CraneParams hoist_crane() {
  CraneParams c = paper_crane();
  c.hoist.configured = true;
  c.hoist.min_length_m = 1.0;
  c.hoist.max_length_m = 8.0;
  c.hoist.speed_max_mps = 0.5;
  c.hoist.accel_max_mps2 = 0.5;
  return c;
}

TEST(SimWorldHoist, WithoutAProfileTheRopeIsFixed) {
  auto world = make_world("initial_state: {theta_rad: 0.01}", hoist_crane());
  EXPECT_FALSE(world->hoisting());
  world->advance_to(5 * kNsPerSecond);
  EXPECT_EQ(world->rope().length_m, 1.6);
  EXPECT_EQ(world->rope_at(2 * kNsPerSecond).speed_mps, 0.0);
  // The same trajectory as a world of a crane without any hoist.
  auto plain = make_world("initial_state: {theta_rad: 0.01}");
  plain->advance_to(5 * kNsPerSecond);
  for (int i = 0; i < kStateSize; ++i) EXPECT_EQ(world->state()[i], plain->state()[i]);
}

TEST(SimWorldHoist, TheRopeFollowsTheProfileAndThePlantFeelsIt) {
  auto world = make_world(
      "initial_state: {v_mps: 0.1, theta_rad: 0.01}\n"
      "hoist:\n"
      "  - {from_s: 1.0, speed_mps: 0.5, target_m: 8.0}\n"
      "  - {from_s: 20.0, speed_mps: 0.5, target_m: 1.0}\n",
      hoist_crane());
  EXPECT_TRUE(world->hoisting());
  world->start(0);
  const NonlinearPlant& plant = world->plant();
  const double p0 = plant.momentum(world->state(), world->rope());
  double worst = 0.0, longest = 0.0, swing_at_8m = 0.0, swing_at_end = 0.0;
  for (TimeNs t = 10 * kMs; t <= 40 * kNsPerSecond; t += 10 * kMs) {
    world->advance_to(t);
    worst = std::max(worst, std::abs(plant.momentum(world->state(), world->rope()) - p0));
    longest = std::max(longest, world->rope().length_m);
    const double amp = std::abs(world->state()[kTheta]);
    if (t > 17 * kNsPerSecond && t < 20 * kNsPerSecond) swing_at_8m = std::max(swing_at_8m, amp);
    if (t > 37 * kNsPerSecond) swing_at_end = std::max(swing_at_end, amp);
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(longest, 8.0, 1e-5);
  EXPECT_NEAR(world->rope().length_m, 1.0, 1e-5);
  EXPECT_EQ(world->rope().speed_mps, 0.0);
  // The history holds the rope too: 1 s after the epoch it had not moved yet.
  // (Older than the history: the oldest kept, so only check within it.)
  EXPECT_NEAR(world->rope_at(world->time() - 500 * kMs).length_m, 1.0, 1e-5);
  // Lowering damped the swing angle, hoisting up excited it again.
  EXPECT_GT(swing_at_end, 1.5 * swing_at_8m);
}

TEST(SimWorldHoist, ProfileIsReadStrictly) {
  const auto error = [](const std::string& text, const CraneParams& c) -> std::string {
    try {
      make_world(text, c);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_THAT(error("hoist:\n  - {from_s: 0.0, speed_mps: 0.5, target_m: 4.0}\n", paper_crane()),
              HasSubstr("hoist: a hoist profile needs the crane's hoist"));
  EXPECT_THAT(error("hoist:\n  - {from_s: 0.0, speed_mps: 0.5, target_m: 0.5}\n", hoist_crane()),
              HasSubstr("hoist[0].target_m"));
  EXPECT_THAT(error("hoist:\n  - {from_s: 0.0, speed_mps: 0.7, target_m: 4.0}\n", hoist_crane()),
              HasSubstr("hoist[0].speed_mps"));
}

}  // namespace
}  // namespace craned::drivers::sim
