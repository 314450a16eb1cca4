// Helpers shared by the safety tests: the paper's crane with its controller
// settings from config/crane.yaml, and a small synthetic learned model.
#pragma once

#include <memory>
#include <string>

#include "craned/controllers/factory.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/offline/model_fitting.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace craned::safety::test {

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

/// A plausible model (x_d ~ v + 2 v^2, a flat state grid) with the right fingerprints.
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
  StateGridSpec g;
  g.v_nodes = 5;
  g.amplitude_nodes = 2;
  g.phase_nodes = 4;
  const std::size_t n = 5 * 2 * 4;
  std::vector<double> reach(n), stop(n);
  for (int iv = 0; iv < 5; ++iv) {
    const double v = -0.3 + 0.15 * iv;
    for (int k = 0; k < 8; ++k) {
      reach[static_cast<std::size_t>(iv * 8 + k)] = std::max(0.0, v + 2.0 * v * v);
      stop[static_cast<std::size_t>(iv * 8 + k)] = 10.0 * std::abs(v);
    }
  }
  m.state = StatePredictor::from_parts(c.crane.v_max_mps, c.crane.rope_length_m,
                                       c.crane.gravity_mps2, g, reach, stop, 0.01, 0.2, 0.0);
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
