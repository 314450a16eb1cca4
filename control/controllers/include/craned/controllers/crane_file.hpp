// The crane-and-controllers file (config/crane.yaml): the crane's physical
// parameters and the settings of its controllers, in ONE file that every
// other configuration names by path instead of copying it:
//
//   crane:                 craned::read_crane_params
//   braking_mpc, paper_braking_mpc, positioning_mpc, fast_positioning,
//   uniform_acceleration:  craned::read_controllers_config
//
// Nothing else may be in it (unknown keys are errors). craned.yaml and
// craned-hw.yaml name it with a top-level `crane_config: crane.yaml`, the
// scenario files with `scenario.crane_config: ../crane.yaml`; the path is
// relative to the naming file's folder. A naming file that also defines one of
// these sections itself is an error (a duplicate definition): the crane is
// configured once. The learned safe-distance model's fingerprints are computed
// from the values read here, so the file a model was learned on can be named
// from anywhere.
//
// Threads: start-up only.
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/model/crane_params.hpp"

namespace craned {

struct CraneFile {
  std::string file;  ///< the path it was read from (resolved)
  CraneParams crane;
  std::shared_ptr<const ControllersConfig> controllers;
};

/// The sections a crane file holds, in order.
inline constexpr const char* kCraneFileSections[] = {
    "crane",           "braking_mpc",      "paper_braking_mpc",
    "positioning_mpc", "fast_positioning", "uniform_acceleration"};

/// Reads a crane file strictly. Throws config::ConfigError (missing file,
/// invalid YAML, a missing, unknown or bad key: each names file:line: key).
CraneFile load_crane_file(const std::string& file);
/// The same, with `adjust` applied to the crane before the controllers'
/// settings are read (they depend on it: e.g. the braking horizon on the
/// swing period); the offline tools' --drive / --rope-length overrides.
CraneFile load_crane_file(const std::string& file, const std::function<void(CraneParams&)>& adjust);

/// Reads `holder.key` (a path relative to `base_dir`) and loads the crane file
/// it names. Errors inside that file name it (file:line: key) and end with
/// "(crane file named by SOURCE:LINE: KEY)"; a missing file is an error on
/// `key`. `root`, the naming file's root mapping, must not define any of the
/// crane file's sections itself.
CraneFile read_crane_file_reference(config::MapReader& holder, const std::string& key,
                                    const std::string& base_dir, const config::MapReader& root);

}  // namespace craned
