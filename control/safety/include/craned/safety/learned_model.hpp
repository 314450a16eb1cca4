// The learned safe-distance model as the safety cycle uses it: the velocity
// model (samples as in the paper's Table 1, coefficients, residuals, margin),
// the optional state-aware grid (state_predictor.hpp), the fingerprints of
// the crane and of the controllers it was learned with, and the digest of
// its content. Reading and writing the file crane-learn writes
// (config/safe-distance*.yaml), with its digest and the physics check at
// load, is craned_safety_offline's (craned/safety/offline/learned_model_io.hpp).
//
// Threads: built at start-up; the predictors' predict() runs in the cycle.
#pragma once

#include <optional>
#include <string>

#include "craned/safety/safe_distance_model.hpp"
#include "craned/safety/state_predictor.hpp"

namespace craned::safety {

/// Who the model was learned for.
struct ModelFingerprints {
  std::string crane;         ///< craned::fingerprint(CraneParams)
  std::string normal_kind;   ///< "fast" | "mpc" | "ua": accelerated the crane before braking
  std::string normal;        ///< craned::fingerprint(normal_kind, ControllersConfig)
  std::string braking_kind;  ///< "optimal" | "paper" | "ua"
  std::string braking;       ///< craned::fingerprint(braking_kind, ControllersConfig)
};

struct LearnedModel {
  ModelFingerprints fingerprints;
  double rope_length_m = 0.0;  ///< copied from the crane, for the state grid
  double gravity_mps2 = 0.0;
  double v_max_mps = 0.0;
  double dv_mps = 0.0;  ///< sample spacing used by crane-learn
  SafeDistanceModel velocity;
  std::optional<StatePredictor> state;
  /// Hex SHA-256 of the content (learned_model_io.hpp: content_text()), as
  /// checked at load; "" for a model built in memory. A stop-performance
  /// monitor keys its persisted region margins to it.
  std::string content_sha256;
};

}  // namespace craned::safety
