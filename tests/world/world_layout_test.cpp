// The world schema (craned/world/world_layout.hpp): reading, motion, the ray
// caster, and the ideal 1-D lidar crane-scenario measures with.
#include "craned/world/world_layout.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace craned::world {
namespace {

using ::testing::HasSubstr;

WorldLayout layout(const std::string& text) {
  auto r = config::MapReader::from_string(text, "world.yaml");
  WorldLayout w = read_world_layout(r);
  r.finish();
  return w;
}

std::string error_of(const std::string& text) {
  try {
    layout(text);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(WorldLayout, ABoxIsGivenByItsCentreAndItsNearFaceIsHalfItsLengthCloser) {
  const WorldLayout w = layout(
      "obstacles:\n  - {name: person, shape: box, x_m: 1.4, y_m: 0.0, width_m: 0.4, "
      "length_m: 0.4}\n");
  ASSERT_EQ(w.obstacles.size(), 1u);
  const Obstacle& o = w.obstacles[0];
  EXPECT_EQ(o.name, "person");
  EXPECT_DOUBLE_EQ(o.x_near_at(0.0), 1.2);
  EXPECT_DOUBLE_EQ(o.x_far_at(0.0), 1.6);
  // The ray caster and the ideal lidar see the same face.
  EXPECT_NEAR(w.cast_ray(0.3, 0.0, 0.0, 0.0), 0.9, 1e-12);
  EXPECT_DOUBLE_EQ(w.nearest_face_ahead(0.3, 0.0, 0.09), 1.2);
}

TEST(WorldLayout, ACircleFaceIsItsCentreMinusItsRadius) {
  const WorldLayout w =
      layout("obstacles:\n  - {shape: circle, x_m: 2.0, y_m: 0.0, width_m: 0.5}\n");
  EXPECT_DOUBLE_EQ(w.obstacles[0].x_near_at(0.0), 1.75);
  EXPECT_NEAR(w.cast_ray(0.0, 0.0, 0.0, 0.0), 1.75, 1e-12);
  EXPECT_DOUBLE_EQ(w.nearest_face_ahead(0.0, 0.0, 0.09), 1.75);
}

TEST(WorldLayout, MotionAppearanceAndStandingStill) {
  const WorldLayout w = layout(R"(
obstacles:
  - {shape: box, x_m: 3.4, y_m: 0.0, width_m: 0.4, length_m: 0.4, vx_mps: -1.0, appear_s: 2.0,
     moves_until_s: 3.5, disappear_s: 10.0}
)");
  const Obstacle& o = w.obstacles[0];
  EXPECT_FALSE(o.present_at(1.99));
  EXPECT_TRUE(o.present_at(2.0));
  EXPECT_NEAR(o.x_near_at(2.0), 3.2, 1e-12);
  EXPECT_NEAR(o.x_near_at(3.0), 2.2, 1e-12);
  EXPECT_NEAR(o.x_near_at(3.5), 1.7, 1e-12);
  EXPECT_NEAR(o.x_near_at(8.0), 1.7, 1e-12);  // stands still after moves_until_s
  EXPECT_NEAR(w.cast_ray(0.0, 0.0, 0.0, 3.0), 2.2, 1e-12);
  EXPECT_NEAR(w.cast_ray(0.0, 0.0, 0.0, 8.0), 1.7, 1e-12);
  EXPECT_TRUE(std::isinf(w.cast_ray(0.0, 0.0, 0.0, 10.0)));       // gone
  EXPECT_TRUE(std::isnan(w.nearest_face_ahead(0.0, 1.0, 0.09)));  // not there yet
}

TEST(WorldLayout, TheIdealLidarSeesOnlyTheLaneAheadAndNotWhatIsBehind) {
  const WorldLayout w = layout(R"(
obstacles:
  - {shape: box, x_m: 2.0, y_m: 0.0, width_m: 0.4, length_m: 0.4}
  - {shape: box, x_m: 1.0, y_m: 1.0, width_m: 0.4, length_m: 0.4}   # beside the rail
  - {shape: box, x_m: 1.5, y_m: 0.25, width_m: 0.4, length_m: 0.2}  # reaches into the lane
  - {shape: box, x_m: -1.0, y_m: 0.0, width_m: 0.4, length_m: 0.4}  # behind
)");
  EXPECT_DOUBLE_EQ(w.nearest_face_ahead(0.0, 0.0, 0.09), 1.4);
  // A lane narrower than the third box's reach: the first box.
  EXPECT_DOUBLE_EQ(w.nearest_face_ahead(0.0, 0.0, 0.04), 1.8);
  // Past the box, under the payload: still counted until wholly behind.
  EXPECT_DOUBLE_EQ(w.nearest_face_ahead(2.1, 0.0, 0.04), 1.8);
  EXPECT_TRUE(std::isnan(w.nearest_face_ahead(2.3, 0.0, 0.04)));
  // Towards -x: the far face of the box behind (x in [-1.2, -0.8]) ...
  EXPECT_DOUBLE_EQ(w.nearest_face_behind(0.0, 0.0, 0.09), -0.8);
  // ... past the lane-reaching box, its far face (x in [1.4, 1.6]) ...
  EXPECT_DOUBLE_EQ(w.nearest_face_behind(1.7, 0.0, 0.09), 1.6);
  // ... not in a narrower lane, where the box behind is next; and a box the
  // trolley is over counts both ways until wholly ahead.
  EXPECT_DOUBLE_EQ(w.nearest_face_behind(1.7, 0.0, 0.04), -0.8);
  EXPECT_DOUBLE_EQ(w.nearest_face_behind(1.9, 0.0, 0.04), 2.2);
  EXPECT_TRUE(std::isnan(w.nearest_face_behind(-1.3, 0.0, 0.09)));
}

TEST(WorldLayout, WallsEndEveryRayButAreNotObstaclesOfTheIdealLidar) {
  const WorldLayout w = layout("hall: {x_min_m: -2, x_max_m: 8, y_min_m: -3, y_max_m: 3}\n");
  EXPECT_NEAR(w.cast_ray(1.0, 0.0, 0.0, 0.0), 7.0, 1e-12);
  EXPECT_NEAR(w.cast_ray(1.0, 0.0, std::numbers::pi, 0.0), 3.0, 1e-12);
  EXPECT_NEAR(w.cast_ray(1.0, 0.0, std::numbers::pi / 2, 0.0), 3.0, 1e-12);
  EXPECT_TRUE(std::isnan(w.nearest_face_ahead(1.0, 0.0, 0.09)));
}

TEST(WorldLayout, ReadStrictlyNamingTheKey) {
  EXPECT_THAT(error_of("obstacles:\n  - {shape: box, x_m: 1, y_m: 0, width_m: 0.4, colour: red}\n"),
              HasSubstr("obstacles[0].colour: unknown key"));
  EXPECT_THAT(
      error_of("obstacles:\n  - {shape: circle, x_m: 1, y_m: 0, width_m: 0.4, length_m: 1}\n"),
      HasSubstr("obstacles[0].length_m: unknown key"));
  EXPECT_THAT(error_of("obstacles:\n  - {shape: cone, x_m: 1, y_m: 0, width_m: 0.4}\n"),
              HasSubstr("obstacles[0].shape: must be one of circle, box"));
  EXPECT_THAT(error_of("obstacles:\n  - {shape: box, y_m: 0, width_m: 0.4}\n"),
              HasSubstr("obstacles[0].x_m: required key is missing"));
  EXPECT_THAT(error_of("obstacles:\n  - {shape: box, x_m: 1, y_m: 0, width_m: 0.4, appear_s: 2, "
                       "moves_until_s: 1}\n"),
              HasSubstr("obstacles[0].moves_until_s: must be >= appear_s"));
  EXPECT_THAT(error_of("obstacles:\n  - {shape: box, x_m: 1, y_m: 0, width_m: 0.4, appear_s: 2, "
                       "disappear_s: 2}\n"),
              HasSubstr("obstacles[0].disappear_s: must be after appear_s"));
  EXPECT_THAT(error_of("hall: {x_min_m: 3, x_max_m: 1, y_min_m: -3, y_max_m: 3}\n"),
              HasSubstr("hall.x_max_m: must be greater than x_min_m"));
  EXPECT_THAT(error_of("obstacles:\n  - {shape: box, x_m: 1, y_m: 0, width_m: -0.4}\n"),
              HasSubstr("obstacles[0].width_m: must be in (0, 1000]"));
  EXPECT_THAT(error_of("obstacles: []\nrobots: 1\n"), HasSubstr("robots: unknown key"));
  EXPECT_THAT(error_of("obstacles:\n  - {shape: box, x_m: 1, y_m: 0, width_m: 0.4}\n"),
              HasSubstr("(no error)"));
}

}  // namespace
}  // namespace craned::world
