// Test helpers: craned configurations derived from config/craned.yaml, with
// edits, written to a fresh temporary folder; and a learned safe-distance
// model made on the spot (the paper's fit x_d = 0.0005 v^3 - 0.0002 v^2 +
// 2.3243 v sampled at 0.02 m/s steps), so the tests do not depend on a
// crane-learn run.
#pragma once

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/factory.hpp"
#include "craned/daemon/daemon_config.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/model_fitting.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace craned::daemon::testing {

inline std::string source_path(const std::string& relative) {
  return std::string(CRANED_SOURCE_DIR) + "/" + relative;
}

/// A fresh folder under the system temp dir, removed with the object.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "craned-test-XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

/// The paper's velocity model, with the fingerprints of `config`'s crane
/// and controllers (or others, to test the refusal).
inline safety::LearnedModel paper_model(const DaemonConfig& config) {
  safety::LearnedModel m;
  m.fingerprints = safety::SafetyCycle::expected_fingerprints(
      config.crane, *config.controllers, config.normal_kind, config.braking_kind);
  m.rope_length_m = config.crane.rope_length_m;
  m.gravity_mps2 = config.crane.gravity_mps2;
  m.v_max_mps = config.crane.v_max_mps;
  m.dv_mps = 0.02;
  std::vector<safety::VelocitySample> samples;
  for (int i = 1; i <= 15; ++i) {
    safety::VelocitySample s;
    s.v_mps = 0.02 * i;
    s.payload_reach_m =
        0.0005 * std::pow(s.v_mps, 3) - 0.0002 * s.v_mps * s.v_mps + 2.3243 * s.v_mps;
    s.trolley_distance_m = s.payload_reach_m;
    samples.push_back(s);
  }
  m.velocity = safety::fit_safe_distance_model(samples, safety::PolynomialSpec{3, true});
  return m;
}

/// config/craned.yaml as a YAML tree, with the learned model replaced by
/// the paper's velocity model and every path made absolute; and the crane
/// file it names (config/crane.yaml) as a second tree, written beside it as
/// crane.yaml (craned.yaml's crane_config names that copy).
class ConfigFixture {
 public:
  /// `crane_file`: the crane file copied beside it (source-relative), e.g.
  /// config/crane-velocity.yaml for the speed-controlled drive; the trolley
  /// drive's mode follows the crane's.
  explicit ConfigFixture(const std::string& crane_file = "config/crane.yaml")
      : root_(YAML::LoadFile(source_path("config/craned.yaml"))),
        crane_(YAML::LoadFile(source_path(crane_file))) {
    if (crane_["crane"]["drive"] && crane_["crane"]["drive"]["mode"]) {
      root_["drivers"]["trolley_drive"]["parameters"]["mode"] =
          crane_["crane"]["drive"]["mode"].as<std::string>();
    }
    root_["dds"]["config_file"] = source_path("config/cyclonedds.xml");
    root_["safe_distance"]["model"] = "velocity";
    root_["safe_distance"]["file"] = dir_.file("safe-distance.yaml");
    root_["crane_config"] = dir_.file("crane.yaml");
    // The model's fingerprints come from the (unedited) crane and controllers.
    write_crane();
    const DaemonConfig c = read_daemon_config(text(), dir_.file("base.yaml"));
    safety::save_learned_model(paper_model(c), dir_.file("safe-distance.yaml"));
  }

  /// craned.yaml's tree.
  YAML::Node& root() { return root_; }
  /// The crane file's tree (crane: and the four controller sections).
  YAML::Node& crane() { return crane_; }
  std::string text() const { return emit(root_); }
  /// Writes the configuration as `name` and the crane file as crane.yaml in
  /// the temp folder; returns the configuration's path.
  std::string write(const std::string& name = "craned.yaml") const {
    write_crane();
    const std::string path = dir_.file(name);
    std::ofstream(path) << text();
    return path;
  }
  std::string crane_file() const { return dir_.file("crane.yaml"); }
  DaemonConfig load() const { return load_daemon_config(write()); }
  const TempDir& dir() const { return dir_; }

 private:
  static std::string emit(const YAML::Node& n) {
    YAML::Emitter e;
    e << n;
    return e.c_str();
  }
  void write_crane() const { std::ofstream(crane_file()) << emit(crane_); }

  TempDir dir_;
  YAML::Node root_;
  YAML::Node crane_;
};

}  // namespace craned::daemon::testing
