// The file crane-learn writes (config/safe-distance*.yaml): the velocity
// model (samples as in the paper's Table 1, coefficients, residuals, margin),
// the optional state-aware grid (state_predictor.hpp), the fingerprints of the
// crane and of the controllers it was learned with, and a digest of all of it.
//
// Loading refuses, each with a ConfigError naming the file, the key and the
// values:
//   * a model learned for another crane or other controller settings
//     (fingerprints, including each controller's behaviour revision);
//   * a model whose content does not match its digest (content_sha256:
//     SHA-256 over a canonical text of every learned number and string,
//     content_text()): any number changed anywhere after crane-learn wrote it;
//   * with check_learned_physics() (load_checked_model() runs it): a state
//     grid node whose reach is below what physics allows from that node (the
//     braking-limit LP of crane-limit, relaxed to the swing and reversing the
//     learned runs showed), or a velocity sample below it; this catches a
//     scaled or corrupted table that was given a fresh digest.
//
// File format 2 (format: 2). Version 1 files (no digest, the polar grid)
// are refused with a request to relearn.
//
// Threads: start-up and offline tools only.
#pragma once

#include <optional>
#include <string>

#include "craned/model/config_reader.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/safety/safe_distance_model.hpp"
#include "craned/safety/state_predictor.hpp"

namespace craned::safety {

inline constexpr int kLearnedModelFormat = 2;

/// Who the model was learned for.
struct ModelFingerprints {
  std::string crane;           ///< craned::fingerprint(CraneParams)
  std::string normal_kind;     ///< "fast" | "mpc" | "ua": accelerated the crane before braking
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
  /// Hex SHA-256 of content_text(): set by load_learned_model (checked) and
  /// by to_yaml's caller save_learned_model; "" for a model built in memory.
  std::string content_sha256;
};

/// The canonical text the digest is taken over: one line per learned field,
/// numbers as %.17g (exact), in a fixed order. Formatting, comments and key
/// order of the YAML file do not enter it; every value does.
std::string content_text(const LearnedModel& model);
/// Hex SHA-256 of content_text() (OpenSSL EVP).
std::string content_digest(const LearnedModel& model);
/// Hex SHA-256 of any bytes (OpenSSL EVP); throws std::runtime_error if
/// OpenSSL fails.
std::string sha256_hex(const std::string& bytes);

/// YAML text of the model (section `safe_distance_model:`), with its digest.
std::string to_yaml(const LearnedModel& model);
/// Writes to_yaml() to `file` (throws std::runtime_error naming the file).
void save_learned_model(const LearnedModel& model, const std::string& file);

/// Reads a model strictly (config::ConfigError with file:line:key) and
/// checks its digest. When `expected` is given, each fingerprint must match
/// exactly, otherwise a ConfigError names the key, the file's fingerprint
/// and the expected one.
LearnedModel load_learned_model(const std::string& file,
                                const ModelFingerprints* expected = nullptr);
LearnedModel read_learned_model(config::MapReader& root, const ModelFingerprints* expected);

/// The physics sanity check (see the header comment).
struct PhysicsCheckOptions {
  /// Check every stride-th node along each axis of the state grid (and the
  /// last one): 1 checks every node with v > 0.
  int stride = 1;
  /// The 27 sub-nodes of every refined cell (else its centre only).
  bool all_sub_nodes = true;
  /// A learned reach R is refused when even (R + l sin theta0) (1 + rel) +
  /// abs is proved infeasible: rel/abs cover the linearised model of the LP.
  /// The LP's swing bound max(theta_max, the run's largest swing) and its
  /// reversing allowance are relaxed by (1 + rel) and 1e-4 too.
  double relative_tolerance = 0.02;
  double absolute_tolerance_m = 0.001;
  bool check_velocity_samples = true;
};

struct PhysicsCheckReport {
  int checked = 0;        ///< LP questions asked (grid nodes + velocity samples)
  int unknown = 0;        ///< questions the solver could not decide (not refused)
  double seconds = 0.0;   ///< wall time of the check
  /// Smallest (learned reach + l sin theta0) / (LP bound) seen, where the LP
  /// bound was computed (compute_bounds); 0 if not computed.
  double smallest_ratio = 0.0;
};

/// Throws config::ConfigError (key safe_distance_model.state.reach_m or
/// .velocity.samples, naming the node, its state, the learned value and what
/// physics requires) for the first learned reach that is physically too
/// short. `source` names the file in the message. With `compute_bounds`, the
/// LP bound itself is computed for every checked node (slow: crane-learn's
/// self-check), to report smallest_ratio.
PhysicsCheckReport check_learned_physics(const LearnedModel& model, const CraneParams& crane,
                                         const std::string& source,
                                         const PhysicsCheckOptions& options = {},
                                         bool compute_bounds = false);

/// What start-up uses: load_learned_model (fingerprints, digest), then
/// check_learned_physics with `options` (the default subset of
/// default_load_physics_check()).
PhysicsCheckOptions default_load_physics_check();
LearnedModel load_checked_model(const std::string& file, const CraneParams& crane,
                                const ModelFingerprints& expected,
                                PhysicsCheckReport* report = nullptr);

}  // namespace craned::safety
