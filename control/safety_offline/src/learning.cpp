#include "craned/safety/offline/learning.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "craned/controllers/factory.hpp"
#include "craned/model/plant.hpp"

namespace craned::safety {

LearnedSamples learn_velocity_samples(const CraneParams& crane,
                                      const ControllersConfig& controllers,
                                      const std::string& normal_kind,
                                      const std::string& braking_kind,
                                      const VelocityLearnSettings& settings) {
  if (!(settings.dv_mps > 0.0) || !(settings.v_max_mps > 0.0)) {
    throw std::invalid_argument("learning needs dv > 0 and v_max > 0");
  }
  const NonlinearPlant plant(crane);
  std::vector<double> targets;
  for (int k = 0;; ++k) {
    const double v = k * settings.dv_mps;
    if (v > settings.v_max_mps - 1e-9) break;
    targets.push_back(v);
  }
  targets.push_back(settings.v_max_mps);

  LearnedSamples out;
  double previous_t = -1.0;
  for (double v_k : targets) {
    auto normal = make_nominal_controller(normal_kind, crane, controllers);
    auto braking = make_braking_controller(braking_kind, crane, controllers);
    const State rest = make_state(0.0, 0.0, 0.0, 0.0);
    AccelerationRun acc{rest, 0.0, true};
    if (v_k > 0.0) {
      acc = accelerate_until(*normal, plant, rest, settings.far_target_m, v_k,
                             settings.accel_timeout_s);
      if (!acc.reached && acc.state[kV] < v_k - settings.speed_tolerance_mps) {
        char msg[160];
        std::snprintf(
            msg, sizeof msg,
            "the normal controller '%s' reached only %.4f m/s of v_k = %.4f m/s in %.0f s",
            normal_kind.c_str(), acc.state[kV], v_k, settings.accel_timeout_s);
        throw std::runtime_error(msg);
      }
    }
    if (v_k > 0.0 && acc.t_s == previous_t) {
      out.merged_targets.push_back(v_k);
      continue;
    }
    previous_t = acc.t_s;
    const BrakingRun run = run_braking(*braking, plant, acc.state, acc.t_s, settings.run);
    if (!run.reached_rest) {
      char msg[160];
      std::snprintf(msg, sizeof msg,
                    "braking with '%s' from %.4f m/s did not come to rest in %.0f s",
                    braking_kind.c_str(), acc.state[kV], settings.run.max_time_s);
      throw std::runtime_error(msg);
    }
    out.samples.push_back(run.sample);
  }
  return out;
}

PredictorEvaluation evaluate_predictors(const CraneParams& crane,
                                        const ControllersConfig& controllers,
                                        const std::string& braking_kind, const LearnedModel& model,
                                        int n, std::uint64_t seed, double amplitude_max_rad,
                                        const BrakingRunSettings& run) {
  const NonlinearPlant plant(crane);
  auto braking = make_braking_controller(braking_kind, crane, controllers);
  std::mt19937_64 rng(seed);
  PredictorEvaluation e;
  for (int i = 0; i < n; ++i) {
    const State s = random_envelope_state(rng, crane, amplitude_max_rad);
    const BrakingRun r = run_braking(*braking, plant, s, 0.0, run);
    const double actual = r.sample.payload_reach_m;
    e.states.push_back(s);
    e.actual_m.push_back(actual);
    e.velocity_error_m.push_back(model.velocity.predict(std::max(s[kV], 0.0)) - actual);
    if (model.state) {
      e.state_error_m.push_back(model.state->predict(s[kV], s[kTheta], s[kThetaDot]).reach_m -
                                actual);
    }
  }
  return e;
}

ErrorStats error_stats(std::vector<double> errors) {
  ErrorStats st;
  st.count = static_cast<int>(errors.size());
  if (errors.empty()) return st;
  std::sort(errors.begin(), errors.end());
  auto quantile = [&](double q) {  // linear interpolation between order statistics
    const double pos = q * static_cast<double>(errors.size() - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
    const std::size_t hi = std::min(lo + 1, errors.size() - 1);
    return errors[lo] + (pos - static_cast<double>(lo)) * (errors[hi] - errors[lo]);
  };
  st.min_m = errors.front();
  st.max_m = errors.back();
  st.median_m = quantile(0.5);
  st.p95_m = quantile(0.95);
  st.optimistic = static_cast<int>(
      std::count_if(errors.begin(), errors.end(), [](double x) { return x < 0.0; }));
  return st;
}

}  // namespace craned::safety
