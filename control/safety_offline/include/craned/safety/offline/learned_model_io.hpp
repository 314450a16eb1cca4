// The file crane-learn writes (config/safe-distance*.yaml) and the safety
// cycle built from it. Loading refuses, each with a ConfigError naming the
// file, the key and the values:
//   * a model learned for another crane or other controller settings
//     (fingerprints, including each controller's behaviour revision);
//   * a model whose content does not match its digest (content_sha256:
//     SHA-256 over a canonical text of every learned number and string,
//     content_text()): any number changed anywhere after crane-learn wrote it;
//   * with check_learned_physics() (load_checked_model() and
//     load_safety_cycle() run it): a state grid node whose reach is below what
//     physics allows from that node (the braking-limit LP of crane-limit,
//     relaxed to the swing and reversing the learned runs showed), or a
//     velocity sample below it; this catches a scaled or corrupted table that
//     was given a fresh digest.
// File format 4 (format: 4): a small YAML header and each large array as one
// text of numbers; format 1 to 3 files (no digest, the polar grid, the arrays
// as YAML sequences) are refused with a request to relearn.
// docs/safe-distance.md, section 4.
//
// Library craned_safety_offline. Threads: start-up and offline tools only.
#pragma once

#include <memory>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace craned::safety {

/// The format this craned reads and crane-learn writes (`format:`).
/// 3: a braking that ends at rest counts the payload's remaining free swing
/// in its reach (run_braking); format-2 reaches may be short by up to
/// l x 1.5 mrad near rest and are refused.
/// 4: the same values; each large array of the state grid (reach_m ...
/// sub_children) is one YAML scalar of numbers separated by spaces (a literal
/// block, 10 a line) instead of a YAML sequence: yaml-cpp built one node per
/// number, and a 5 MB model took seconds to load.
inline constexpr int kLearnedModelFormat = 4;
/// What the learned values mean (the version content_text() and so the
/// digest name): 3 since the remaining free swing is counted (format 3).
/// Bumped when a model must be learned again, not when only the file's
/// syntax changes: a file converted to a new syntax keeps its digest, and
/// the stop monitor's persisted margins keyed to it (stop_monitor.hpp).
inline constexpr int kLearnedContentVersion = 3;

/// The canonical text the digest is taken over: one line per learned field,
/// numbers as %.17g (exact), in a fixed order. Formatting, comments and key
/// order of the YAML file do not enter it; every value does.
std::string content_text(const LearnedModel& model);
/// Hex SHA-256 of content_text() (OpenSSL EVP).
std::string content_digest(const LearnedModel& model);
/// Hex SHA-256 of any bytes (OpenSSL EVP); throws std::runtime_error if
/// OpenSSL fails.
std::string sha256_hex(const std::string& bytes);

/// The numbers of one format-4 array text: separated by spaces, tabs or
/// newlines, each read by std::from_chars (exact), finite and in `range`,
/// `min_size`..`max_size` of them. Throws std::invalid_argument naming the
/// position ("value 17 (counting from 1) ...") and the text found.
std::vector<double> parse_number_text(const std::string& text, config::Range range,
                                      std::size_t min_size, std::size_t max_size);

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
  /// The 27 sub-nodes of every refinement block (else its centre only).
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
  int checked = 0;       ///< LP questions asked (grid nodes + velocity samples)
  int unknown = 0;       ///< questions the solver could not decide (not refused)
  double seconds = 0.0;  ///< wall time of the check
  /// Smallest (learned reach + l sin theta0) / (LP bound) seen, where the LP
  /// bound was computed (compute_bounds); 0 if not computed.
  double smallest_ratio = 0.0;
};

/// Throws config::ConfigError (key safe_distance_model.state.reach_m,
/// .state.sub_reach_m or .velocity.samples, naming the node, its state, the
/// learned value and what physics requires) for the first learned reach that
/// is physically too short. `source` names the file in the message. With
/// `compute_bounds`, the LP bound itself is computed for every checked node
/// (slow), to report smallest_ratio.
PhysicsCheckReport check_learned_physics(const LearnedModel& model, const CraneParams& crane,
                                         const std::string& source,
                                         const PhysicsCheckOptions& options = {},
                                         bool compute_bounds = false);

/// What start-up uses: every grid node with v > 0, the centre of every
/// refinement block, every velocity sample.
PhysicsCheckOptions default_load_physics_check();
/// load_learned_model (fingerprints, digest), then check_learned_physics
/// with default_load_physics_check().
LearnedModel load_checked_model(const std::string& file, const CraneParams& crane,
                                const ModelFingerprints& expected,
                                PhysicsCheckReport* report = nullptr);

/// Loads settings.safe_distance.file with load_checked_model() (its
/// fingerprints against this crane and these controllers, its digest, the
/// physics check: config::ConfigError naming the key and the values) and
/// builds the SafetyCycle on it.
std::unique_ptr<SafetyCycle> load_safety_cycle(const CraneParams& crane,
                                               std::shared_ptr<const ControllersConfig> controllers,
                                               const std::string& normal_kind,
                                               const std::string& braking_kind,
                                               const SafetySettings& settings);

}  // namespace craned::safety
