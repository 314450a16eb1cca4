// One world file, three users: the sim drivers' SimWorld (its ray caster,
// what the sim lidar scans), crane-scenario's ideal lidar (the distance in
// the scenario's trace) and sick-sim (the ranges of its LMDscandata
// telegram, decoded by the sick_cola driver's parser) must put the same
// obstacle at the same place, at every period of a run with obstacles that
// appear, walk, stop and disappear, and one beside the rail.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/sick/cola.hpp"
#include "craned/drivers/sim/world.hpp"
#include "craned/safety/offline/scenario.hpp"
#include "sim_world.hpp"

namespace craned {
namespace {

const std::string kSrc = CRANED_SOURCE_DIR;
const std::string kWorldFile = kSrc + "/tests/world/agreement-world.yaml";
constexpr double kTrolleyX = 0.3;  // the trolley stands here (no GOTO in the run)
constexpr double kPeriod = 0.05;   // the scenario's period; sick-sim scans at 20 Hz to match
constexpr double kHallEnd = 8.0;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A scenario file whose world: is the world file's text, verbatim.
std::string write_scenario(const std::filesystem::path& dir) {
  const std::string path = (dir / "agreement-scenario.yaml").string();
  std::ofstream out(path);
  out << "scenario:\n"
         "  name: agreement\n"
         "  crane_config: "
      << kSrc
      << "/config/crane.yaml\n"
         "  normal: mpc\n"
         "  braking: optimal\n"
         "  initial_position_m: "
      << kTrolleyX
      << "\n"
         "  target_m: 1.0\n"
         "  goto_time_s: 100.0\n"  // never: the trolley stands
         "  duration_s: 5.0\n"
         "safe_distance:\n"
         "  model: state\n"
         "  file: "
      << kSrc
      << "/config/safe-distance.yaml\n"
         "  payload_width_m: 0.1\n"
         "  payload_height_m: 0.1\n"
         "  expansion_k: 0.8\n"
         "  sensor_latency_s: 0.0\n"
         "supervisor:\n"
         "  auto_resume: false\n"
         "  clear_hysteresis_m: 0.2\n"
         "  clear_time_s: 2.0\n"
      << read_file(kWorldFile);
  return path;
}

drivers::sim::SimWorld sim_world() {
  config::MapReader root = config::MapReader::from_file(kWorldFile);
  config::MapReader w = root.map("world");
  return drivers::sim::SimWorld(CraneParams{}, drivers::sim::read_sim_world_config(w));
}

/// sick-sim's telegram of scan k, decoded by the driver's parser.
drivers::RangeScan sick_scan(const sicksim::World& world, std::uint64_t k) {
  std::mt19937 rng(1);
  const auto ranges = sicksim::simulate_ranges_mm(world, k, rng);
  const std::string telegram = sicksim::encode_scandata(world, ranges, 1, 1, 0, {});
  drivers::sick::ScanTelegram meta;
  drivers::RangeScan scan;
  const auto err = drivers::sick::parse_scandata(telegram, {}, meta, scan);
  EXPECT_FALSE(err) << drivers::sick::to_string(err.code) << " at " << err.field;
  return scan;
}

TEST(OneWorld, SimWorldTheScenarioAndSickSimSeeTheSameObstacleAtTheSamePlace) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("craned-world-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const safety::ScenarioSpec spec = safety::load_scenario(write_scenario(dir));
  std::filesystem::remove_all(dir);
  ASSERT_EQ(spec.world.obstacles.size(), 3u);
  const safety::ScenarioResult run = safety::run_scenario(spec);

  const drivers::sim::SimWorld sim = sim_world();
  sicksim::World sick = sicksim::load_world_file(kWorldFile);
  sick.scanner.frequency_hz = 1.0 / kPeriod;
  sick.scanner.fov_deg = 180.0;
  sick.scanner.resolution_deg = 0.5;
  sick.scanner.range_max_m = 20.0;
  const int ahead = sick.scanner.beams() / 2;  // beam 180: straight ahead

  int with_obstacle = 0, walker_nearest = 0;
  for (std::size_t k = 0; k < run.trace.size(); ++k) {
    const safety::TraceRow& row = run.trace[k];
    const double t = row.t_s;
    const double x = row.state[kX];
    ASSERT_NEAR(x, kTrolleyX, 1e-12) << "the trolley stands";
    sick.scanner.x_m = x;
    const drivers::RangeScan scan = sick_scan(sick, k);
    ASSERT_NEAR(scan.angle_start_rad + ahead * scan.angle_step_rad, 0.0, 1e-6);

    const double cast = sim.cast_ray(x, 0.0, 0.0, t);
    const double telegram = scan.range_m[static_cast<std::size_t>(ahead)];
    if (std::isnan(row.true_distance_m)) {
      // Nothing in the lane: the ray runs to the hall's end wall.
      EXPECT_NEAR(cast, kHallEnd - x, 1e-9) << "t = " << t;
    } else {
      ++with_obstacle;
      EXPECT_NEAR(cast, row.true_distance_m, 1e-9) << "t = " << t;
      if (t > 2.6 && t < 4.0) ++walker_nearest;
    }
    EXPECT_NEAR(telegram, cast, 0.0005 + 1e-6) << "t = " << t << " (whole millimetres)";

    // Every beam of sick-sim's fan is SimWorld's ray at that angle (the post
    // beside the rail included).
    for (int i = 0; i < scan.count; ++i) {
      const double angle = sick.scanner.beam_angle_rad(i);
      const double r = sim.cast_ray(x, 0.0, angle, t);
      const float got = scan.range_m[static_cast<std::size_t>(i)];
      if (r > sick.scanner.range_max_m) {
        EXPECT_EQ(got, 0.0f) << "beam " << i << " t = " << t;
      } else {
        ASSERT_NEAR(got, r, 0.0005 + 1e-6) << "beam " << i << " t = " << t;
      }
    }
  }
  // The run really had the obstacles in the lane, and the walker in front.
  EXPECT_GT(with_obstacle, 80);
  EXPECT_GT(walker_nearest, 20);
  // The walker stands at 1.45 m from 3 s and is gone at 4 s; the person (2.0 m) is nearest
  // otherwise.
  EXPECT_NEAR(run.trace[70].true_distance_m, 1.45 - kTrolleyX, 1e-9);
  EXPECT_NEAR(run.trace[90].true_distance_m, 2.0 - kTrolleyX, 1e-9);
  EXPECT_TRUE(std::isnan(run.trace[5].true_distance_m));
}

TEST(OneWorld, TheScenarioRefusesTheOldObstacleSchemaAndTheSimulationOnlyKeys) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("craned-world-old-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string base = write_scenario(dir);
  auto error_of = [&](const std::string& from, const std::string& to) -> std::string {
    std::string text = read_file(base);
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    const std::string path = (dir / "edited.yaml").string();
    std::ofstream(path) << text;
    try {
      safety::load_scenario(path);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_THAT(error_of("  duration_s: 5.0\n",
                       "  duration_s: 5.0\n  obstacles:\n    - {position_m: 1.2, width_m: 0.4}\n"),
              ::testing::HasSubstr("scenario.obstacles: the obstacles are in the world: section"));
  EXPECT_THAT(error_of("world:\n", "world:\n  tick_s: 0.001\n"),
              ::testing::HasSubstr("world.tick_s: unknown key"));
  EXPECT_THAT(error_of("safe_distance:\n", "crane:\n  rope_length_m: 2.0\nsafe_distance:\n"),
              ::testing::HasSubstr("crane: duplicate definition"));
  EXPECT_THAT(error_of("/config/crane.yaml\n", "/config/no-crane.yaml\n"),
              ::testing::HasSubstr("scenario.crane_config: '"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace craned
