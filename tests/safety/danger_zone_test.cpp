// DangerZone: the corrected eq. (21) with the latency term.
#include "craned/safety/danger_zone.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace craned::safety;

TEST(DangerZone, LengthAndAreaFollowTheFormula) {
  ZoneSettings s;  // w = h = 0.1, K = 0.8, T = 0.05, l = 1.6
  s.sensor_latency_s = 0.1;
  const DangerZone zone(s);
  const double x_d = 0.25, theta = 0.01, v_rel = 0.2;
  const Zone z = zone.compute(x_d, theta, v_rel);
  const double expected = 0.1 * 1.8 + x_d + 1.6 * std::sin(theta) + v_rel * (0.05 + 0.1);
  EXPECT_NEAR(z.length_m, expected, 1e-12);
  EXPECT_NEAR(z.area_m2, expected * 0.1 * 1.8, 1e-12);
  EXPECT_NEAR(z.front_reach_m, expected - 0.09, 1e-12);
  EXPECT_NEAR(z.latency_travel_m, 0.03, 1e-12);
}

TEST(DangerZone, PayloadBehindShortensTheZoneAndARecedingObstacleEarnsNoCredit) {
  const DangerZone zone(ZoneSettings{});
  const Zone ahead = zone.compute(0.2, 0.01, 0.1);
  const Zone behind = zone.compute(0.2, -0.01, 0.1);
  EXPECT_NEAR(ahead.length_m - behind.length_m, 2 * 1.6 * std::sin(0.01), 1e-12);
  const Zone receding = zone.compute(0.2, 0.0, -0.5);
  EXPECT_NEAR(receding.length_m, 0.18 + 0.2, 1e-12);
}

TEST(DangerZone, ImpactSpeed) {
  const DangerZone zone(ZoneSettings{});
  const double x_d = 0.2, v = 0.2;
  const Zone z = zone.compute(x_d, 0.0, v);
  // Outside the front reach: no impact.
  EXPECT_EQ(DangerZone::impact_speed_mps(z.front_reach_m + 0.01, z, x_d, v), 0.0);
  // Already at the payload's front edge: full speed.
  EXPECT_NEAR(DangerZone::impact_speed_mps(z.front_reach_m - x_d - 0.01, z, x_d, v), v, 1e-12);
  // Half the braking travel left: v sqrt(1/2) under uniform deceleration.
  const double half = z.front_reach_m - 0.5 * x_d;
  EXPECT_NEAR(DangerZone::impact_speed_mps(half, z, x_d, v), v * std::sqrt(0.5), 1e-12);
}
