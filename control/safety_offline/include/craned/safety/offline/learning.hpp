// The offline learning of the safe distance (paper Fig. 3a) and the
// evaluation of both predictors on held-out states, on the NONLINEAR plant.
// Used by crane-learn and the tests.
//
// Threads: offline only.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "craned/controllers/controllers_config.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/offline/braking_run.hpp"

namespace craned::safety {

struct VelocityLearnSettings {
  double v_max_mps = 0.3;
  double dv_mps = 0.02;
  /// The normal controller drives towards x0 + far_target_m ("far away":
  /// far enough for v_max to be reached before the approach to the target;
  /// the positioning MPC keeps its speed and swing limits at any distance).
  double far_target_m = 5.0;
  double accel_timeout_s = 60.0;
  /// Accept a speed this far below v_k when the normal controller levels off
  /// just under it (at v_max); the sample records the speed actually reached.
  double speed_tolerance_mps = 0.005;
  BrakingRunSettings run;
};

struct LearnedSamples {
  std::vector<VelocitySample> samples;  ///< v is the speed actually reached (>= v_k)
  /// v_k whose first period at v >= v_k was the previous v_k's too (the speed
  /// rose by more than dv in one period): the same run, recorded once.
  std::vector<double> merged_targets;
};

/// v_k = 0, dv, 2 dv, ... up to v_max (v_max itself included): start at rest,
/// accelerate with the normal controller until v >= v_k, then brake with the
/// braking controller. Throws std::runtime_error naming v_k when the normal
/// controller cannot reach a speed or the braking never comes to rest.
LearnedSamples learn_velocity_samples(const CraneParams& crane,
                                      const ControllersConfig& controllers,
                                      const std::string& normal_kind,
                                      const std::string& braking_kind,
                                      const VelocityLearnSettings& settings);

/// predicted - actual for each held-out state (actual: run_braking on the
/// nonlinear plant with the braking controller; obstacle at rest, v_rel = v).
struct PredictorEvaluation {
  std::vector<State> states;
  std::vector<double> actual_m;
  std::vector<double> velocity_error_m;  ///< velocity model: predict(max(v, 0)) - actual
  std::vector<double> state_error_m;     ///< state model (empty without a state grid)
};

/// `n` states from random_envelope_state(seed, amplitude_max_rad).
PredictorEvaluation evaluate_predictors(const CraneParams& crane,
                                        const ControllersConfig& controllers,
                                        const std::string& braking_kind, const LearnedModel& model,
                                        int n, std::uint64_t seed, double amplitude_max_rad,
                                        const BrakingRunSettings& run);

struct ErrorStats {
  double min_m = 0.0;
  double median_m = 0.0;
  double p95_m = 0.0;
  double max_m = 0.0;
  int optimistic = 0;  ///< how many errors are < 0 (predicted less than actual)
  int count = 0;
};
ErrorStats error_stats(std::vector<double> errors);

}  // namespace craned::safety
