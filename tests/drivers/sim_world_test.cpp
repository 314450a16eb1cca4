// SimWorld: the plant, lazy advance, history, configuration.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "craned/drivers/sim/world.hpp"
#include "sim_helpers.hpp"

namespace craned::drivers::sim {
namespace {

using test::kMs;
using test::make_world;
using test::paper_crane;

TEST(SimWorld, FreeSwingPeriodIsTheLinearisedOne) {
  // Trolley free (no force): small swings oscillate at sqrt((M+m) g / (l M)).
  auto world = make_world("initial_state: {theta_rad: 0.005}\nhistory_s: 0.01");
  const double omega = paper_crane().swing_frequency_radps();
  const double expected_period_s = 2.0 * std::numbers::pi / omega;

  std::vector<double> up_crossings_s;
  double prev = world->state()[kTheta];
  for (TimeNs t = kMs; t <= 12'000 * kMs; t += kMs) {
    world->advance_to(t);
    const double th = world->state()[kTheta];
    if (prev < 0.0 && th >= 0.0) {
      up_crossings_s.push_back(to_seconds(t) - 1e-3 * th / (th - prev));  // linear interpolation
    }
    prev = th;
  }
  ASSERT_GE(up_crossings_s.size(), 4u);
  const double period_s =
      (up_crossings_s.back() - up_crossings_s.front()) / (up_crossings_s.size() - 1);
  EXPECT_NEAR(period_s, expected_period_s, 1e-3 * expected_period_s);
}

TEST(SimWorld, FreeMotionConservesEnergyAndMomentum) {
  auto world = make_world("initial_state: {v_mps: 0.2, theta_rad: 0.05, theta_dot_radps: -0.1}");
  const NonlinearPlant& plant = world->plant();
  const double e0 = plant.energy(world->state());
  const double p0 = plant.momentum(world->state());
  for (TimeNs t = 0; t <= 20 * kNsPerSecond; t += 50 * kMs) {
    world->advance_to(t);
    EXPECT_NEAR(plant.energy(world->state()), e0, 1e-9 * e0);
    EXPECT_NEAR(plant.momentum(world->state()), p0, 1e-9 * std::abs(p0));
  }
  EXPECT_GT(world->state()[kX], 3.0);  // it did move
}

TEST(SimWorld, ConstantForceChangesMomentumByForceTimesTime) {
  auto world = make_world("{}");
  world->start(0);
  world->actuator().mode = Actuator::Mode::kForce;
  world->actuator().force_n = 4.0;
  world->advance_to(3 * kNsPerSecond);
  EXPECT_NEAR(world->plant().momentum(world->state()), 4.0 * 3.0, 1e-9);
}

TEST(SimWorld, ManySmallAdvancesGiveExactlyTheStateOfOneLongOne) {
  auto lazy = make_world("initial_state: {theta_rad: 0.01}");
  auto once = make_world("initial_state: {theta_rad: 0.01}");
  for (auto* w : {lazy.get(), once.get()}) {
    w->start(0);
    w->actuator().mode = Actuator::Mode::kForce;
    w->actuator().force_n = 2.5;
  }
  // Irregular steps, not on the tick grid, some repeated, one going back.
  TimeNs t = 0;
  const TimeNs steps[] = {1, 999'999, 3 * kMs + 7, 0, 50 * kMs, 12'345'678, 1};
  for (int i = 0; t < 4 * kNsPerSecond; ++i) {
    t += steps[i % 7];
    lazy->advance_to(t);
    if (i % 11 == 0) lazy->advance_to(t - 5 * kMs);  // earlier: ignored
  }
  once->advance_to(t);
  for (int i = 0; i < kStateSize; ++i) EXPECT_EQ(lazy->state()[i], once->state()[i]) << i;
  EXPECT_EQ(lazy->time(), once->time());
  EXPECT_NE(lazy->state()[kX], 0.0);
}

TEST(SimWorld, StartsAtTheFirstAdvanceAndResolvesTimeToTicks) {
  auto world = make_world("initial_state: {v_mps: 0.1}");
  world->advance_to(5 * kNsPerSecond);
  EXPECT_TRUE(world->started());
  EXPECT_EQ(world->epoch(), 5 * kNsPerSecond);
  world->advance_to(5 * kNsPerSecond + 2'500'000);  // 2.5 ms later: two ticks
  EXPECT_EQ(world->time(), 5 * kNsPerSecond + 2 * kMs);
  EXPECT_NEAR(world->state()[kX], 0.1 * 0.002, 1e-12);
}

TEST(SimWorld, HistoryReturnsPastStatesAndCountsMisses) {
  auto world = make_world("initial_state: {v_mps: 0.1}\nhistory_s: 0.1");
  world->start(0);
  world->advance_to(kNsPerSecond);
  EXPECT_NEAR(world->state_at(950 * kMs)[kX], 0.095, 1e-12);
  EXPECT_NEAR(world->state_at(950 * kMs + 400'000)[kX], 0.095, 1e-12);  // the tick before
  EXPECT_EQ(world->history_misses(), 0u);
  world->state_at(500 * kMs);  // older than 0.1 s
  EXPECT_EQ(world->history_misses(), 1u);
}

TEST(SimWorld, ObstaclesAppearWalkAndDisappear) {
  auto world = make_world(R"(
obstacles:
  - {shape: circle, x_m: 3.0, y_m: 0.0, width_m: 0.4, vx_mps: -0.5, appear_s: 1.0, disappear_s: 4.0}
)");
  EXPECT_TRUE(std::isinf(world->cast_ray(0, 0, 0, 0.5)));                 // not there yet
  EXPECT_NEAR(world->cast_ray(0, 0, 0, 1.0), 2.8, 1e-12);                 // appears at x = 3
  EXPECT_NEAR(world->cast_ray(0, 0, 0, 3.0), 3.0 - 1.0 - 0.2, 1e-12);     // walked 1 m towards us
  EXPECT_TRUE(std::isinf(world->cast_ray(0, 0, 0, 4.0)));                 // gone
  EXPECT_TRUE(std::isinf(world->cast_ray(0, 0, std::numbers::pi, 2.0)));  // behind us: nothing
}

TEST(SimWorld, BoxesAndHallWalls) {
  auto world = make_world(R"(
hall: {x_min_m: -2.0, x_max_m: 10.0, y_min_m: -3.0, y_max_m: 3.0}
obstacles:
  - {shape: box, x_m: 5.0, y_m: 0.0, width_m: 1.0, length_m: 2.0}
)");
  EXPECT_NEAR(world->cast_ray(0, 0, 0, 0), 4.0, 1e-12);                     // box face at x = 4
  EXPECT_NEAR(world->cast_ray(0, 0, std::numbers::pi, 0), 2.0, 1e-12);      // back wall
  EXPECT_NEAR(world->cast_ray(0, 0, std::numbers::pi / 2, 0), 3.0, 1e-12);  // side wall
  EXPECT_NEAR(world->cast_ray(0, 1.0, 0, 0), 10.0, 1e-12);  // passes the box: far wall
  EXPECT_EQ(world->cast_ray(5.0, 0.0, 0, 0), 0.0);          // inside the box
}

TEST(SimWorldConfig, RejectsUnknownKeysAndBadValuesNamingThem) {
  auto key_of = [](const std::string& text) -> std::string {
    try {
      make_world(text);
    } catch (const config::ConfigError& e) {
      return e.key_path();
    }
    return "(no error)";
  };
  EXPECT_EQ(key_of("tick: 0.001"), "tick");
  EXPECT_EQ(key_of("tick_s: 0.5"), "tick_s");
  EXPECT_EQ(key_of("obstacles:\n  - {shape: triangle, x_m: 1, y_m: 0, width_m: 0.4}"),
            "obstacles[0].shape");
  EXPECT_EQ(key_of("obstacles:\n  - {shape: circle, x_m: 1, y_m: 0, width_m: 0.4, length_m: 1}"),
            "obstacles[0].length_m");  // a circle has no length
  EXPECT_EQ(key_of("obstacles:\n  - {shape: circle, x_m: 1, y_m: 0, width_m: -0.4}"),
            "obstacles[0].width_m");
  EXPECT_EQ(
      key_of(
          "obstacles:\n  - {shape: box, x_m: 1, y_m: 0, width_m: 1, appear_s: 2, disappear_s: 1}"),
      "obstacles[0].disappear_s");
  EXPECT_EQ(key_of("hall: {x_min_m: 1, x_max_m: 0, y_min_m: -1, y_max_m: 1}"), "hall.x_max_m");
  EXPECT_EQ(key_of("initial_state: {theta: 0.1}"), "initial_state.theta");
  EXPECT_EQ(key_of("{}"), "(no error)");
}

}  // namespace
}  // namespace craned::drivers::sim
