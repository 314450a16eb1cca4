// Integrity of the shipped learned models at load: the digest refuses any
// changed number, and the physics check refuses a table that was scaled and
// given a fresh digest (issue 9: state.reach_m x 0.3 passed --check-config
// and the scenario then collided). Both through load_safety_cycle (the
// daemon's and --check-config's path) and run_scenario (crane-scenario's).
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <sstream>

#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/model_fitting.hpp"
#include "craned/safety/offline/scenario.hpp"
#include "test_models.hpp"

using namespace craned;
using namespace craned::safety;

namespace {

std::string read_text(const std::string& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string temp_file(const std::string& name) {
  return std::string(CRANED_BINARY_DIR) + "/" + name;
}

struct Shipped {
  const char* crane_file;
  const char* model_file;
  const char* normal;
  const char* braking;
};

LearnedModel load_shipped(const Shipped& p, CraneParams& crane,
                          std::shared_ptr<const ControllersConfig>& controllers) {
  crane = load_crane_params(test::source_path(p.crane_file));
  config::MapReader root = config::MapReader::from_file(test::source_path(p.crane_file));
  controllers = read_controllers_config(root, crane);
  const ModelFingerprints expected =
      SafetyCycle::expected_fingerprints(crane, *controllers, p.normal, p.braking);
  return load_learned_model(test::source_path(p.model_file), &expected);
}

/// The model with every state-grid reach multiplied by `factor` (digest recomputed on save).
LearnedModel scaled_state(const LearnedModel& m, double factor) {
  LearnedModel out = m;
  StateGridData d = m.state->data();
  for (double& r : d.reach_m) r *= factor;
  out.state = StatePredictor::from_parts(m.rope_length_m, m.gravity_mps2, m.state->envelope(),
                                         m.state->spec(), std::move(d));
  return out;
}

const Shipped kShipped[] = {
    {"config/crane.yaml", "config/safe-distance.yaml", "mpc", "optimal"},
    {"config/crane.yaml", "config/safe-distance-ua.yaml", "ua", "optimal"},
    {"config/crane.yaml", "config/safe-distance-fast.yaml", "fast", "optimal"},
    {"config/crane-large.yaml", "config/safe-distance-large.yaml", "mpc", "optimal"},
};

}  // namespace

TEST(ModelIntegrity, ShippedModelsPassTheDigestAndThePhysicsCheckAtEveryNode) {
  for (const Shipped& p : kShipped) {
    CraneParams crane;
    std::shared_ptr<const ControllersConfig> controllers;
    const LearnedModel m = load_shipped(p, crane, controllers);
    EXPECT_EQ(m.content_sha256, content_digest(m)) << p.model_file;
    PhysicsCheckOptions all;
    all.stride = 1;
    const PhysicsCheckReport r = check_learned_physics(m, crane, p.model_file, all);
    EXPECT_GT(r.checked, 100) << p.model_file;
    std::cout << "[ physics  ] " << p.model_file << ": " << r.checked << " nodes and samples in "
              << r.seconds << " s, " << r.unknown << " undecided\n";
  }
}

TEST(ModelIntegrity, AChangedNumberAnywhereIsRefusedByTheDigest) {
  const std::string text = read_text(test::source_path("config/safe-distance.yaml"));
  // The leading digit of the first number after: a grid node, a cell margin,
  // a velocity sample, the envelope, a fingerprint.
  for (const std::string key :
       {"    reach_m: |\n      ", "    reach_margin_m: |\n      ", "payload_reach_m: 0.00",
        "envelope: {v_mps: ", "crane_fingerprint: M="}) {
    std::string edited = text;
    const std::size_t at = edited.find(key);
    ASSERT_NE(at, std::string::npos) << key;
    const std::size_t i = at + key.size();
    ASSERT_TRUE(std::isdigit(static_cast<unsigned char>(edited[i]))) << key;
    edited[i] = edited[i] == '9' ? '8' : static_cast<char>(edited[i] + 1);
    const std::string file = temp_file("integrity_edited.yaml");
    std::ofstream(file) << edited;
    try {
      load_learned_model(file, nullptr);
      ADD_FAILURE() << "an edit after '" << key << "' was accepted";
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("content_sha256"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("integrity_edited.yaml"), std::string::npos) << e.what();
    }
  }
  // Formatting is not content: the file without its comments loads.
  std::string uncommented;
  std::istringstream lines(text);
  for (std::string l; std::getline(lines, l);) {
    if (l.rfind("#", 0) != 0) uncommented += l + "\n";
  }
  const std::string file = temp_file("integrity_uncommented.yaml");
  std::ofstream(file) << uncommented;
  EXPECT_NO_THROW(load_learned_model(file, nullptr));
}

// The issue's case: state.reach_m x 0.3 with a recomputed digest.
TEST(ModelIntegrity, AScaledTableWithAFreshDigestIsRefusedByThePhysicsCheck) {
  for (const Shipped& p : kShipped) {
    CraneParams crane;
    std::shared_ptr<const ControllersConfig> controllers;
    const LearnedModel m = load_shipped(p, crane, controllers);
    const std::string file = temp_file("integrity_scaled.yaml");
    save_learned_model(scaled_state(m, 0.3), file);
    // The digest alone accepts it (it was recomputed) ...
    EXPECT_NO_THROW(load_learned_model(file, nullptr));
    // ... the start-up path does not: load_safety_cycle (craned, --check-config).
    SafetySettings s = test::default_settings(PredictorKind::kState);
    s.safe_distance.file = file;
    try {
      load_safety_cycle(crane, controllers, p.normal, p.braking, s);
      ADD_FAILURE() << p.model_file << " scaled by 0.3 was accepted";
    } catch (const config::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("safe_distance_model.state.reach_m"), std::string::npos) << what;
      EXPECT_NE(what.find("physically impossible"), std::string::npos) << what;
      EXPECT_NE(what.find("integrity_scaled.yaml"), std::string::npos) << what;
    }
  }
}

TEST(ModelIntegrity, AScaledTableIsRefusedByTheScenarioLoader) {
  ScenarioSpec spec = load_scenario(test::source_path("config/scenarios/paper-sim.yaml"));
  CraneParams crane;
  std::shared_ptr<const ControllersConfig> controllers;
  const LearnedModel m = load_shipped(kShipped[0], crane, controllers);
  const std::string file = temp_file("integrity_scaled_scenario.yaml");
  save_learned_model(scaled_state(m, 0.3), file);
  spec.safety.safe_distance.file = file;
  EXPECT_THROW(run_scenario(spec), config::ConfigError);
}

TEST(ModelIntegrity, ScaledVelocitySamplesAreRefused) {
  CraneParams crane;
  std::shared_ptr<const ControllersConfig> controllers;
  LearnedModel m = load_shipped(kShipped[0], crane, controllers);
  std::vector<VelocitySample> samples = m.velocity.samples();
  for (VelocitySample& s : samples) s.payload_reach_m *= 0.3;
  m.velocity = fit_safe_distance_model(samples, m.velocity.spec());
  m.state.reset();
  try {
    check_learned_physics(m, crane, "scaled", default_load_physics_check());
    FAIL() << "scaled velocity samples were accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("safe_distance_model.velocity.samples"), std::string::npos)
        << e.what();
  }
}

// A table scaled by less is still refused: every scale from 0.3 to 0.9 (the
// learned reaches are within a few per cent of the physical limit where the
// swing limit binds); the largest refused factor is printed for the docs.
TEST(ModelIntegrity, TheCheckRefusesEveryScaleUpToNinetyPercent) {
  CraneParams crane;
  std::shared_ptr<const ControllersConfig> controllers;
  const LearnedModel m = load_shipped(kShipped[0], crane, controllers);
  double largest_refused = 0.0;
  for (int percent = 30; percent <= 100; percent += 5) {
    const double f = percent / 100.0;
    bool refused = false;
    try {
      check_learned_physics(scaled_state(m, f), crane, "scaled", default_load_physics_check());
    } catch (const config::ConfigError&) {
      refused = true;
      largest_refused = f;
    }
    if (percent <= 90) {
      EXPECT_TRUE(refused) << "scale " << f;
    }
    if (percent == 100) {
      EXPECT_FALSE(refused) << "the model itself";
    }
  }
  std::cout << "[ physics  ] largest refused scale factor (steps of 0.05): " << largest_refused
            << "\n";
}
