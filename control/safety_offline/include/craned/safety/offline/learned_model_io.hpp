// The file crane-learn writes (config/safe-distance*.yaml) and the safety
// cycle built from it. Loading checks the fingerprints: a model learned for
// another crane or other controller settings is refused with an error that
// names both fingerprints.
//
// Library craned_safety_offline. Threads: start-up and offline tools only.
#pragma once

#include <memory>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace craned::safety {

/// YAML text of the model (section `safe_distance_model:`).
std::string to_yaml(const LearnedModel& model);
/// Writes to_yaml() to `file` (throws std::runtime_error naming the file).
void save_learned_model(const LearnedModel& model, const std::string& file);

/// Reads a model strictly (config::ConfigError with file:line:key). When
/// `expected` is given, each fingerprint must match exactly, otherwise a
/// ConfigError names the key, the file's fingerprint and the expected one.
LearnedModel load_learned_model(const std::string& file,
                                const ModelFingerprints* expected = nullptr);
LearnedModel read_learned_model(config::MapReader& root, const ModelFingerprints* expected);

/// Loads settings.safe_distance.file, checks its fingerprints against this
/// crane and these controllers (config::ConfigError naming both) and builds
/// the SafetyCycle on it.
std::unique_ptr<SafetyCycle> load_safety_cycle(const CraneParams& crane,
                                               std::shared_ptr<const ControllersConfig> controllers,
                                               const std::string& normal_kind,
                                               const std::string& braking_kind,
                                               const SafetySettings& settings);

}  // namespace craned::safety
