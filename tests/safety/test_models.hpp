// Helpers shared by the safety tests: the paper's crane with its controller
// settings from config/crane.yaml, and a small synthetic learned model.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <ostream>
#include <random>
#include <string>

#include "craned/controllers/factory.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/offline/model_fitting.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace craned::safety::test {

/// The seed of a randomised test: CRANED_TEST_SEED if set (to repeat a run),
/// else drawn at run time (the test prints it).
inline std::uint64_t run_time_seed() {
  if (const char* s = std::getenv("CRANED_TEST_SEED")) return std::strtoull(s, nullptr, 10);
  return std::random_device{}();
}

/// A shipped learned model with the crane file and controllers it was learned for.
struct Shipped {
  const char* crane_file;
  const char* model_file;
  const char* normal;
  const char* braking;
};

inline void PrintTo(const Shipped& s, std::ostream* os) {
  *os << s.model_file;
}

inline std::string source_path(const std::string& relative) {
  return std::string(CRANED_SOURCE_DIR) + "/" + relative;
}

struct CraneSetup {
  CraneParams crane;
  std::shared_ptr<const ControllersConfig> controllers;
};

inline CraneSetup paper_crane() {
  const std::string file = source_path("config/crane.yaml");
  CraneSetup s;
  s.crane = load_crane_params(file);
  config::MapReader root = config::MapReader::from_file(file);
  s.controllers = read_controllers_config(root, s.crane);
  return s;
}

/// A small state grid over the crane's envelope (2 x 5 x 3 x 3 nodes): reach
/// 2.5 v + 0.05 m for v > 0 (above the physical limit everywhere, so the
/// physics check at load accepts it), 0.02 m otherwise, whatever the swing.
inline StatePredictor synthetic_state(const CraneParams& crane) {
  StateEnvelope env{crane.v_max_mps + 0.001, crane.theta_max_rad, 1.5 * crane.theta_max_rad};
  StateGridSpec g;
  g.v_nodes = 5;
  g.theta_nodes = 3;
  g.omega_nodes = 3;
  g.region_v = 2;
  g.region_theta = 1;
  g.region_omega = 1;
  StateGridData d;
  for (int iv = 0; iv < 10; ++iv) {  // 5 nodes per direction of travel
    const double v = iv < 5 ? -env.v_mps + env.v_mps * iv / 4.0 : env.v_mps * (iv - 5) / 4.0;
    for (int k = 0; k < 9; ++k) {
      d.reach_m.push_back(v > 0.0 ? 2.5 * v + 0.05 : 0.02);
      d.stop_time_s.push_back(10.0 * std::abs(v));
      d.max_swing_rad.push_back(0.05);
    }
  }
  d.reach_margin_m.assign(8 * 2 * 2, 0.01);
  d.stop_time_margin_s.assign(8 * 2 * 2, 0.2);
  return StatePredictor::from_parts(crane.rope_length_m, crane.gravity_mps2, env, g, std::move(d));
}

/// A plausible model (x_d ~ v + 2 v^2, the synthetic state grid) with the right fingerprints.
inline LearnedModel synthetic_model(const CraneSetup& c, const std::string& normal,
                                    const std::string& braking) {
  std::vector<VelocitySample> samples;
  for (int i = 0; i <= 15; ++i) {
    VelocitySample s;
    s.v_mps = 0.02 * i;
    s.payload_reach_m = s.v_mps + 2.0 * s.v_mps * s.v_mps;
    samples.push_back(s);
  }
  LearnedModel m;
  m.fingerprints = SafetyCycle::expected_fingerprints(c.crane, *c.controllers, normal, braking);
  m.rope_length_m = c.crane.rope_length_m;
  m.gravity_mps2 = c.crane.gravity_mps2;
  m.v_max_mps = c.crane.v_max_mps;
  m.dv_mps = 0.02;
  m.velocity = fit_safe_distance_model(samples, PolynomialSpec{});
  m.state = synthetic_state(c.crane);
  return m;
}

inline SafetySettings default_settings(PredictorKind kind) {
  SafetySettings s;
  s.safe_distance.model = kind;
  s.safe_distance.file = "synthetic";
  s.supervisor.auto_resume = true;
  s.supervisor.clear_time_s = 0.5;
  return s;
}

}  // namespace craned::safety::test
