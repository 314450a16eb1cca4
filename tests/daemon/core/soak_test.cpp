// The busy soak (issue 9): one simulated hour of the full loop on the
// simulated crane (nonlinear plant, sim drivers with their noise, the sim
// drive's command timeout), with seeded random obstacles that appear, stand
// or move, and disappear, in both directions of travel, random GOTOs in both
// directions, and supervisor.auto_resume on. Stepped in simulated time, so
// its wall time is the cycle's work only (about 10-20 s on the shared VM).
//
// Printed, one JSON line (and asserted where the issue says "must"):
//   avoidable_collisions  (must be 0)  the expanded payload overlapped an
//                         obstacle that had appeared outside the largest
//                         danger zone and was not walking into the crane
//   unavoidable_collisions             the others (an obstacle that appeared on
//                         the payload, or inside the zone while the trolley
//                         moved towards it, or walked into the payload)
//   swing_violations      cycles with the true |theta| above theta_max + 2.5 %
//   overruns, faults_by_cause, final_mode, gotos, holds, rss_growth_kb
//
// CRANED_SOAK_SEED (default 20261217) and CRANED_SOAK_HOURS (default 1) change
// the run (the obstacles and the GOTOs come from the seed).
#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "craned/daemon/control_loop.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

using safety::Mode;
using testing::LoopRig;

// Reverse travel is protected (issue 10: both corridors watched, a scanner
// at each end of the trolley in config/craned.yaml): asserted like forward.
constexpr bool kReverseTravelProtected = true;

long rss_kb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  in >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

std::uint64_t env_or(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  return v != nullptr ? std::strtoull(v, nullptr, 10) : fallback;
}

struct Spawn {
  double appear_s, disappear_s, x_m, vx_mps, moves_until_s;
};

/// Obstacles: one every 20-60 s, standing for 5-40 s; a third of them walk
/// at up to 0.2 m/s for a few seconds; anywhere along the travel (so on
/// either side of the trolley).
std::vector<Spawn> make_obstacles(std::mt19937_64& rng, double duration_s) {
  std::uniform_real_distribution<double> gap(20.0, 60.0), stay(5.0, 40.0), x(-0.6, 3.4),
      speed(-0.2, 0.2), walk(1.0, 6.0), coin(0.0, 1.0);
  std::vector<Spawn> out;
  for (double t = 10.0; t < duration_s; t += gap(rng)) {
    Spawn s{};
    s.appear_s = t;
    s.disappear_s = t + stay(rng);
    s.x_m = x(rng);
    const bool walks = coin(rng) < 1.0 / 3.0;
    s.vx_mps = walks ? speed(rng) : 0.0;
    s.moves_until_s = walks ? t + walk(rng) : t;
    out.push_back(s);
  }
  return out;
}

TEST(BusySoak, OneSimulatedHourWithRandomObstaclesAndGotosInBothDirections) {
  const std::uint64_t seed = env_or("CRANED_SOAK_SEED", 20261217);
  const double duration_s = 3600.0 * static_cast<double>(env_or("CRANED_SOAK_HOURS", 1));
  std::mt19937_64 rng(seed);
  const std::vector<Spawn> spawns = make_obstacles(rng, duration_s);

  // CRANED_SOAK_MODEL=state: the shipped state model instead of the rig's
  // velocity model (its envelope is a fault input: normal operation must
  // stay inside it; the ctest daemon_soak_state_model_test).
  const char* model = std::getenv("CRANED_SOAK_MODEL");
  const bool state_model = model != nullptr && std::string(model) == "state";
  LoopRig rig([&](YAML::Node& root) {
    testing::armed_without_goto(root);
    if (state_model) {
      root["safe_distance"]["model"] = "state";
      root["safe_distance"]["file"] = testing::source_path("config/safe-distance.yaml");
    }
    root["supervisor"]["auto_resume"] = true;
    YAML::Node obstacles(YAML::NodeType::Sequence);
    for (std::size_t i = 0; i < spawns.size(); ++i) {
      const Spawn& s = spawns[i];
      YAML::Node o;
      o["name"] = "soak-" + std::to_string(i);
      o["shape"] = "box";
      o["x_m"] = s.x_m;
      o["y_m"] = 0.0;
      o["width_m"] = 0.4;
      o["length_m"] = 0.4;
      o["vx_mps"] = s.vx_mps;
      o["appear_s"] = s.appear_s;
      o["disappear_s"] = s.disappear_s;
      o["moves_until_s"] = s.moves_until_s;
      obstacles.push_back(o);
    }
    root["world"]["obstacles"] = obstacles;
    root["world"]["history_s"] = 0.2;
  });
  const DaemonConfig& c = rig.config();
  const auto& obstacles = c.world->obstacles;
  const double l = c.crane.rope_length_m;
  const double half_w =
      0.5 * c.safety.safe_distance.payload_width_m * (1.0 + c.safety.safe_distance.expansion_k);
  // An obstacle that appears closer than this to the payload (in either
  // direction) may be unavoidable: the largest zone plus two cycles.
  const double zone_m = largest_zone_m(c, *rig.system().safety) + 2.0 * c.crane.v_max_mps * 0.05;
  const double swing_bound = c.crane.theta_max_rad * 1.025;

  std::vector<bool> appeared(obstacles.size(), false), unavoidable(obstacles.size(), false),
      collided(obstacles.size(), false);
  int avoidable = 0, avoidable_reverse = 0, unavoidable_hits = 0, swing_violations = 0;
  int gotos = 0, holds = 0, resets = 0;
  std::uniform_real_distribution<double> target(c.travel.x_min_m, c.travel.x_max_m),
      dwell(0.0, 5.0);
  double next_goto_s = 1.0;
  double holding_since_s = -1.0;
  std::uint32_t seq = 1;
  long rss_start = 0;
  Mode last = rig.loop().mode();
  const auto cycles = static_cast<int>(duration_s / c.loop.period_s);
  dds::CommandRecord cmd;
  rt::set_text(cmd.sender, "soak-operator");

  for (int k = 0; k < cycles; ++k) {
    rig.step();
    const CycleRecord r = rig.records().back();
    rig.clear_collected();
    if (k == static_cast<int>(60.0 / c.loop.period_s)) rss_start = rss_kb();  // warmed up
    const double t = r.world_t_s;
    const double centre = r.true_x_m + l * std::sin(r.true_theta_rad);
    if (std::abs(r.true_theta_rad) > swing_bound) ++swing_violations;
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      const world::Obstacle& o = obstacles[i];
      if (!o.present_at(t)) continue;
      const double near = o.x_near_at(t), far = o.x_far_at(t);
      const double gap = std::max(near - (centre + half_w), (centre - half_w) - far);
      if (!appeared[i]) {
        // Unavoidable: it appeared on the payload, inside the largest zone
        // while the trolley was moving towards it, or, beside a crane at
        // rest, within the swing a held payload keeps (the rest criterion's
        // amplitude, leave_factor x swing_rad: it touches with no motion of
        // the crane's). One that appeared close behind, or further beside a
        // crane at rest, must be avoided later.
        appeared[i] = true;
        const double towards = (0.5 * (near + far) > centre ? 1.0 : -1.0) * r.true_v_mps;
        const safety::RestCriterion& rest = c.safety.rest;
        const bool crane_at_rest = std::abs(r.true_v_mps) <= rest.leave_factor * rest.velocity_mps;
        const double rest_swing_m = l * rest.leave_factor * rest.swing_rad;
        unavoidable[i] =
            gap < 0.0 || (gap < zone_m && towards > 0.01) || (crane_at_rest && gap < rest_swing_m);
      }
      if (gap < 0.0 && !collided[i]) {
        collided[i] = true;
        const bool walking_in = o.vx_mps != 0.0 && t < o.moves_until_s;
        if (unavoidable[i] || walking_in) {
          ++unavoidable_hits;
        } else {
          ++avoidable;
          const bool reverse = far < centre;  // met with the payload's rear edge
          if (reverse) ++avoidable_reverse;
          if (!reverse || kReverseTravelProtected) {
            ADD_FAILURE() << "avoidable collision with " << o.name << " at t = " << t
                          << " s, trolley x = " << r.true_x_m << ", v = " << r.true_v_mps
                          << ", mode " << safety::to_string(r.mode);
          } else {
            std::printf(
                "reverse-travel collision (issue 10, not yet protected) with %s at t = "
                "%.2f s, trolley x = %.3f m, v = %.3f m/s, mode %s\n",
                o.name.c_str(), t, r.true_x_m, r.true_v_mps, safety::to_string(r.mode));
          }
        }
      }
    }
    // The operator: random GOTOs in both directions when idle, another
    // target after 20 s of holding, a RESET at rest after a fault.
    const double now_s = r.t_s;
    if (r.mode == Mode::kHolding) {
      if (holding_since_s < 0.0) {
        holding_since_s = now_s;
        ++holds;
      }
    } else {
      holding_since_s = -1.0;
    }
    const bool idle = r.mode == Mode::kIdle;
    const bool held_long = holding_since_s >= 0.0 && now_s - holding_since_s > 20.0;
    if ((idle && last != Mode::kIdle) || held_long) next_goto_s = now_s + dwell(rng);
    if ((idle || held_long) && now_s >= next_goto_s) {
      cmd.kind = dds::CommandKind::kGoto;
      cmd.sequence = seq++;
      cmd.target_m = target(rng);
      rig.channels().commands.try_push(cmd);
      ++gotos;
      next_goto_s = now_s + 1e9;
      holding_since_s = held_long ? now_s : holding_since_s;
    }
    if ((r.mode == Mode::kFault || r.mode == Mode::kEstop) && r.at_rest && k % 20 == 0) {
      cmd.kind = dds::CommandKind::kReset;
      cmd.sequence = seq++;
      rig.channels().commands.try_push(cmd);
      ++resets;
    }
    last = r.mode;
  }
  const long rss_growth = rss_kb() - rss_start;
  const LoopCounters& n = rig.loop().counters();
  std::string faults;
  int fault_total = 0;
  for (int bit = 0; bit < kFaultFlagCount; ++bit) {
    faults += std::string(bit ? ", " : "") + "\"" + fault_flag_name(1u << bit) +
              "\": " + std::to_string(n.faults_raised[static_cast<std::size_t>(bit)]);
    fault_total += static_cast<int>(n.faults_raised[static_cast<std::size_t>(bit)]);
  }
  std::printf(
      "{\"seed\": %llu, \"simulated_s\": %.0f, \"obstacles\": %zu, \"gotos\": %d, \"holds\": %d, "
      "\"resets\": %d, \"avoidable_collisions\": %d, \"avoidable_collisions_reverse\": %d, "
      "\"unavoidable_collisions\": %d, \"swing_violations\": %d, \"overruns\": %llu, "
      "\"faults_by_cause\": {%s}, \"final_mode\": \"%s\", \"rss_growth_kb\": %ld}\n",
      static_cast<unsigned long long>(seed), duration_s, obstacles.size(), gotos, holds, resets,
      avoidable, avoidable_reverse, unavoidable_hits, swing_violations,
      static_cast<unsigned long long>(n.overruns), faults.c_str(),
      safety::to_string(rig.loop().mode()), rss_growth);
  // No avoidable collision, ever, in either direction of travel (forward and
  // reverse are counted apart to say which side failed).
  EXPECT_EQ(avoidable - avoidable_reverse, 0) << "avoidable collisions in forward travel";
  if (kReverseTravelProtected) {
    EXPECT_EQ(avoidable_reverse, 0) << "avoidable collisions in reverse travel";
  }
  EXPECT_GT(gotos, 50) << "a busy hour";
  EXPECT_GT(holds, 10) << "obstacles in the way";
  EXPECT_EQ(n.overruns, 0u) << "simulated time";
  if (state_model) {
    EXPECT_EQ(n.faults_raised[static_cast<std::size_t>(
                  std::countr_zero(static_cast<std::uint32_t>(kFaultOutsideEnvelope)))],
              0u)
        << "normal operation left the learned envelope";
  }
  EXPECT_LT(rss_growth, 4096) << "kB: no growth per cycle";
  (void)fault_total;
}

}  // namespace
}  // namespace craned::daemon
