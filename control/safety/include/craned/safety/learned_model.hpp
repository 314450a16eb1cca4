// The file crane-learn writes (config/safe-distance*.yaml): the velocity
// model (samples as in the paper's Table 1, coefficients, residuals, margin),
// the optional state-aware grid, and the fingerprints of the crane and of the
// controllers it was learned with. Loading checks the fingerprints: a model
// learned for another crane or other controller settings is refused with an
// error that names both fingerprints.
//
// Threads: start-up and offline tools only.
#pragma once

#include <optional>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/safety/safe_distance_model.hpp"
#include "craned/safety/state_predictor.hpp"

namespace craned::safety {

/// Who the model was learned for.
struct ModelFingerprints {
  std::string crane;           ///< craned::fingerprint(CraneParams)
  std::string normal_kind;     ///< "mpc" | "ua": accelerated the crane before braking
  std::string normal;          ///< craned::fingerprint(normal_kind, ControllersConfig)
  std::string braking_kind;    ///< "optimal" | "paper" | "ua"
  std::string braking;         ///< craned::fingerprint(braking_kind, ControllersConfig)
};

struct LearnedModel {
  ModelFingerprints fingerprints;
  double rope_length_m = 0.0;   ///< copied from the crane, for the state grid
  double gravity_mps2 = 0.0;
  double v_max_mps = 0.0;
  double dv_mps = 0.0;          ///< sample spacing used by crane-learn
  SafeDistanceModel velocity;
  std::optional<StatePredictor> state;
};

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

}  // namespace craned::safety
