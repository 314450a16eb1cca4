// The offline learning of the safe distance (paper Fig. 3a), the survey of
// the normal controller's envelope, and the evaluation of both predictors
// on held-out states with an adversarial search, on the NONLINEAR plant.
// Used by crane-learn and the tests.
//
// Threads: offline only (the functions taking `jobs` start that many
// threads, each with its own controllers).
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
/// controller cannot reach a speed or the braking's reach never settles
/// (BrakingRun::reach_settled: at rest, or no longer growing).
LearnedSamples learn_velocity_samples(const CraneParams& crane,
                                      const ControllersConfig& controllers,
                                      const std::string& normal_kind,
                                      const std::string& braking_kind,
                                      const VelocityLearnSettings& settings);

/// What the normal controller does in its own moves: from rest to targets at
/// +-{0.5, 1, 2, 4, 10} s x v_max (short hops that never reach v_max, and
/// long moves that cruise), each simulated on the nonlinear plant to arrival
/// (at most 60 s), observed every 5 ms.
struct EnvelopeSurvey {
  double max_speed_mps = 0.0;
  double max_theta_rad = 0.0;
  double max_omega_rad = 0.0;      ///< largest |sqrt(l/g) theta_dot|
  double max_amplitude_rad = 0.0;  ///< largest sqrt(theta^2 + omega^2)
  int moves = 0;
};
EnvelopeSurvey survey_normal_controller(const CraneParams& crane,
                                        const ControllersConfig& controllers,
                                        const std::string& normal_kind);

/// The envelope learned by default (docs/safe-distance.md):
///   v_mps     = max(v_max, surveyed speed) + 1 mm/s
///   theta_rad = max(theta_max, 1.05 x surveyed |theta|)
///   omega_rad = max(theta_max, 1.10 x surveyed |omega|)
/// i.e. every state whose swing angle and swing rate stay within the swing
/// limit, and what the normal controller itself does, with a margin.
StateEnvelope default_envelope(const CraneParams& crane, const EnvelopeSurvey& survey);

/// predicted - actual for each held-out state (actual: run_braking on the
/// nonlinear plant with the braking controller; obstacle at rest, v_rel = v).
struct PredictorEvaluation {
  StateEnvelope envelope;  ///< the states were drawn uniformly from this box
  std::vector<State> states;
  std::vector<double> actual_m;
  std::vector<double> velocity_error_m;  ///< velocity model: predict(max(v, 0)) - actual
  std::vector<double> state_error_m;     ///< state model (empty without a state grid)
  /// State model: the share of the state's margin the actual reach used,
  /// (actual - interpolated) / (predicted - interpolated); >= 1 is short.
  /// It tests the resolution assumption of the construction (state_predictor.hpp).
  std::vector<double> state_margin_use;
  std::vector<double> actual_stop_s;       ///< time to rest of each run
  std::vector<double> state_stop_error_s;  ///< state model: predicted - actual stop time
};

/// `n` states uniform in `envelope` (random_state_in, `seed`), in `jobs`
/// threads (the result does not depend on `jobs`).
PredictorEvaluation evaluate_predictors(const CraneParams& crane,
                                        const ControllersConfig& controllers,
                                        const std::string& braking_kind, const LearnedModel& model,
                                        const StateEnvelope& envelope, int n, std::uint64_t seed,
                                        const BrakingRunSettings& run, int jobs = 1);

/// The adversarial search: Nelder-Mead in the envelope box (scaled to
/// [-1, 1]^3, points projected onto the box), maximising the shortfall
/// actual - predicted of the state model, from the `starts` held-out states
/// that came closest to being short (the largest share of their cell margin
/// used: (actual - interpolated) / (predicted - interpolated)), each for at
/// most `evaluations_per_start` braking runs, first simplex one grid cell wide.
struct AdversarialStart {
  State start;
  double start_shortfall_m = 0.0;  ///< actual - predicted at the start
  State worst;
  double worst_shortfall_m = 0.0;  ///< the largest found (> 0: optimistic)
  double worst_actual_m = 0.0;
  int evaluations = 0;
};
struct AdversarialResult {
  std::vector<AdversarialStart> starts;
  int evaluations = 0;
  double worst_shortfall_m = 0.0;  ///< over all starts; > 0 means an optimistic state was found
  State worst;
  int optimistic = 0;  ///< evaluated states with shortfall > 0
};
AdversarialResult adversarial_search(const CraneParams& crane, const ControllersConfig& controllers,
                                     const std::string& braking_kind, const LearnedModel& model,
                                     const PredictorEvaluation& held_out, int starts,
                                     int evaluations_per_start, const BrakingRunSettings& run,
                                     int jobs = 1);

struct ErrorStats {
  double min_m = 0.0;
  double median_m = 0.0;
  double p95_m = 0.0;
  double max_m = 0.0;
  int optimistic = 0;  ///< how many errors are < 0 (predicted less than actual)
  int count = 0;
};
ErrorStats error_stats(std::vector<double> errors);

/// The target for the over-prediction: per state the allowance
/// a = max(5 mm, 3 % of the actual reach); the median of error / a must be
/// <= 1 and its 95th percentile <= 2.
struct OverPredictionStats {
  double median_ratio = 0.0;
  double p95_ratio = 0.0;
  bool target_met = false;
};
OverPredictionStats over_prediction_stats(const std::vector<double>& errors_m,
                                          const std::vector<double>& actual_m);

}  // namespace craned::safety
