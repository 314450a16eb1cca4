#include "craned/safety/offline/learning.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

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
    // A braking that leaves the payload swinging (ua) never comes to rest,
    // but its reach is final once it stops growing (run_braking).
    if (!run.reach_settled) {
      char msg[200];
      std::snprintf(
          msg, sizeof msg,
          "braking with '%s' from %.4f m/s neither came to rest nor settled its reach in %.0f s",
          braking_kind.c_str(), acc.state[kV], settings.run.max_time_s);
      throw std::runtime_error(msg);
    }
    out.samples.push_back(run.sample);
  }
  return out;
}

EnvelopeSurvey survey_normal_controller(const CraneParams& crane,
                                        const ControllersConfig& controllers,
                                        const std::string& normal_kind) {
  const NonlinearPlant plant(crane);
  const double T = crane.period_s;
  const double sqrt_l_over_g = std::sqrt(crane.rope_length_m / crane.gravity_mps2);
  constexpr int kObservations = 10;  // every 5 ms at T = 50 ms
  EnvelopeSurvey out;
  for (double seconds : {0.5, 1.0, 2.0, 4.0, 10.0}) {
    for (double sign : {1.0, -1.0}) {
      auto normal = make_nominal_controller(normal_kind, crane, controllers);
      State s = make_state(0.0, 0.0, 0.0, 0.0);
      normal->set_target(sign * seconds * crane.v_max_mps);
      normal->start(s, 0.0);
      for (int k = 0; k < static_cast<int>(60.0 / T); ++k) {
        const double force = normal->step(s, k * T);
        for (int j = 0; j < kObservations; ++j) {
          s = plant.step(s, force, T / kObservations);
          const double omega = sqrt_l_over_g * s[kThetaDot];
          out.max_speed_mps = std::max(out.max_speed_mps, std::abs(s[kV]));
          out.max_theta_rad = std::max(out.max_theta_rad, std::abs(s[kTheta]));
          out.max_omega_rad = std::max(out.max_omega_rad, std::abs(omega));
          out.max_amplitude_rad = std::max(out.max_amplitude_rad, std::hypot(s[kTheta], omega));
        }
        if (k > 0 && normal->last_step().at_rest) break;
      }
      ++out.moves;
    }
  }
  return out;
}

StateEnvelope default_envelope(const CraneParams& crane, const EnvelopeSurvey& survey) {
  StateEnvelope e;
  e.v_mps = std::max(crane.v_max_mps, survey.max_speed_mps) + 0.001;
  e.theta_rad = std::max(crane.theta_max_rad, 1.05 * survey.max_theta_rad);
  e.omega_rad = std::max(crane.theta_max_rad, 1.10 * survey.max_omega_rad);
  return e;
}

namespace {

/// Runs `work(i, braking)` for i in [0, n) in `jobs` threads, a fresh braking
/// controller per block of 64, so the results do not depend on `jobs`.
template <typename Work>
void parallel_runs(int n, int jobs, const CraneParams& crane, const ControllersConfig& controllers,
                   const std::string& braking_kind, Work work) {
  constexpr int kBlock = 64;
  std::atomic<int> next{0};
  std::mutex error_mutex;
  std::string error;
  auto worker = [&]() {
    try {
      for (;;) {
        const int first = next.fetch_add(kBlock);
        if (first >= n) return;
        auto braking = make_braking_controller(braking_kind, crane, controllers);
        for (int i = first; i < std::min(n, first + kBlock); ++i) work(i, *braking);
      }
    } catch (const std::exception& e) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (error.empty()) error = e.what();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, jobs); ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (!error.empty()) throw std::runtime_error(error);
}

}  // namespace

PredictorEvaluation evaluate_predictors(const CraneParams& crane,
                                        const ControllersConfig& controllers,
                                        const std::string& braking_kind, const LearnedModel& model,
                                        const StateEnvelope& envelope, int n, std::uint64_t seed,
                                        const BrakingRunSettings& run, int jobs) {
  const NonlinearPlant plant(crane);
  std::mt19937_64 rng(seed);
  PredictorEvaluation e;
  e.envelope = envelope;
  for (int i = 0; i < n; ++i) {
    e.states.push_back(random_state_in(rng, envelope, crane.rope_length_m, crane.gravity_mps2));
  }
  e.actual_m.assign(static_cast<std::size_t>(n), 0.0);
  e.actual_stop_s.assign(static_cast<std::size_t>(n), 0.0);
  parallel_runs(n, jobs, crane, controllers, braking_kind, [&](int i, Controller& braking) {
    const std::size_t k = static_cast<std::size_t>(i);
    const BrakingRun r = run_braking(braking, plant, e.states[k], 0.0, run);
    e.actual_m[k] = r.sample.payload_reach_m;
    e.actual_stop_s[k] = r.sample.stop_time_s;
  });
  for (std::size_t i = 0; i < e.states.size(); ++i) {
    const State& s = e.states[i];
    e.velocity_error_m.push_back(model.velocity.predict(std::max(s[kV], 0.0)) - e.actual_m[i]);
    if (model.state) {
      const StatePrediction p = model.state->predict(s[kV], s[kTheta], s[kThetaDot]);
      e.state_error_m.push_back(p.reach_m - e.actual_m[i]);
      e.state_stop_error_s.push_back(p.stop_time_s - e.actual_stop_s[i]);
      const double interpolated = model.state->interpolate(s[kV], s[kTheta], s[kThetaDot]).reach_m;
      e.state_margin_use.push_back((e.actual_m[i] - interpolated) /
                                   std::max(1e-12, p.reach_m - interpolated));
    }
  }
  return e;
}

AdversarialResult adversarial_search(const CraneParams& crane, const ControllersConfig& controllers,
                                     const std::string& braking_kind, const LearnedModel& model,
                                     const PredictorEvaluation& held_out, int starts,
                                     int evaluations_per_start, const BrakingRunSettings& run,
                                     int jobs) {
  AdversarialResult out;
  if (!model.state || held_out.state_error_m.empty() || starts <= 0) return out;
  const StatePredictor& sp = *model.state;
  const StateEnvelope& env = held_out.envelope;
  const double sqrt_l_over_g = std::sqrt(crane.rope_length_m / crane.gravity_mps2);
  const NonlinearPlant plant(crane);
  using Point = std::array<double, 3>;  // (v, theta, omega) / envelope half-widths, in [-1, 1]
  auto to_state = [&](const Point& u) {
    return make_state(0.0, u[0] * env.v_mps, u[1] * env.theta_rad,
                      u[2] * env.omega_rad / sqrt_l_over_g);
  };
  auto project = [](Point u) {
    for (double& x : u) x = std::clamp(x, -1.0, 1.0);
    return u;
  };
  // The starts: the held-out states that used the largest share of their
  // margin, (actual - interpolated) / (predicted - interpolated). (Ranking by
  // the shortfall alone picks states of zero reach, where the prediction is
  // the flat extra, from which no search gets anywhere.)
  std::vector<std::size_t> order(held_out.state_error_m.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  const std::vector<double>& use = held_out.state_margin_use;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return use[a] > use[b]; });
  const int count = std::min<int>(starts, static_cast<int>(order.size()));
  out.starts.resize(static_cast<std::size_t>(count));
  std::vector<int> optimistic(static_cast<std::size_t>(count), 0);
  const double step[3] = {2.0 / (sp.spec().v_nodes - 1), 2.0 / (sp.spec().theta_nodes - 1),
                          2.0 / (sp.spec().omega_nodes - 1)};
  parallel_runs(count, jobs, crane, controllers, braking_kind, [&](int si, Controller& braking) {
    AdversarialStart& a = out.starts[static_cast<std::size_t>(si)];
    const std::size_t idx = order[static_cast<std::size_t>(si)];
    a.start = held_out.states[idx];
    a.start_shortfall_m = -held_out.state_error_m[idx];
    a.worst = a.start;
    a.worst_shortfall_m = a.start_shortfall_m;
    a.worst_actual_m = held_out.actual_m[idx];
    // f(u) = shortfall (maximised; Nelder-Mead below minimises -f).
    auto f = [&](const Point& u) {
      const State s = to_state(u);
      const double actual = run_braking(braking, plant, s, 0.0, run).sample.payload_reach_m;
      const double shortfall = actual - sp.predict(s[kV], s[kTheta], s[kThetaDot]).reach_m;
      ++a.evaluations;
      if (shortfall > 0.0) ++optimistic[static_cast<std::size_t>(si)];
      if (shortfall > a.worst_shortfall_m) {
        a.worst_shortfall_m = shortfall;
        a.worst = s;
        a.worst_actual_m = actual;
      }
      return -shortfall;
    };
    const Point u0 = {a.start[kV] / env.v_mps, a.start[kTheta] / env.theta_rad,
                      sqrt_l_over_g * a.start[kThetaDot] / env.omega_rad};
    std::array<Point, 4> x;
    std::array<double, 4> fx;
    x[0] = u0;
    for (int d = 0; d < 3; ++d) {
      Point p = u0;
      p[static_cast<std::size_t>(d)] +=
          (u0[static_cast<std::size_t>(d)] > 0.0 ? -1.0 : 1.0) * step[d];
      x[static_cast<std::size_t>(d + 1)] = project(p);
    }
    fx[0] = -a.start_shortfall_m;
    for (std::size_t i = 1; i < 4; ++i) fx[i] = f(x[i]);
    auto combine = [&](const Point& c, const Point& w, double t) {  // c + t (c - w)
      Point p;
      for (std::size_t d = 0; d < 3; ++d) p[d] = c[d] + t * (c[d] - w[d]);
      return project(p);
    };
    while (a.evaluations < evaluations_per_start) {
      std::array<std::size_t, 4> o = {0, 1, 2, 3};
      std::sort(o.begin(), o.end(), [&](std::size_t p, std::size_t q) { return fx[p] < fx[q]; });
      const std::size_t best = o[0], worst = o[3], second = o[2];
      Point c = {0.0, 0.0, 0.0};
      for (std::size_t i = 0; i < 3; ++i) {
        for (std::size_t d = 0; d < 3; ++d) c[d] += x[o[i]][d] / 3.0;
      }
      double size = 0.0;
      for (std::size_t i = 1; i < 4; ++i) {
        for (std::size_t d = 0; d < 3; ++d)
          size = std::max(size, std::abs(x[o[i]][d] - x[best][d]) / step[d]);
      }
      if (size < 1e-3) break;  // the simplex has shrunk to a thousandth of a cell
      const Point r = combine(c, x[worst], 1.0);
      const double fr = f(r);
      if (fr < fx[best]) {
        const Point e2 = combine(c, x[worst], 2.0);
        const double fe = f(e2);
        if (fe < fr) {
          x[worst] = e2;
          fx[worst] = fe;
        } else {
          x[worst] = r;
          fx[worst] = fr;
        }
      } else if (fr < fx[second]) {
        x[worst] = r;
        fx[worst] = fr;
      } else {
        const bool outside = fr < fx[worst];
        const Point k2 = combine(c, x[worst], outside ? 0.5 : -0.5);
        const double fk = f(k2);
        if (fk < std::min(fr, fx[worst])) {
          x[worst] = k2;
          fx[worst] = fk;
        } else {
          for (std::size_t i = 1; i < 4; ++i) {
            for (std::size_t d = 0; d < 3; ++d)
              x[o[i]][d] = x[best][d] + 0.5 * (x[o[i]][d] - x[best][d]);
            fx[o[i]] = f(x[o[i]]);
          }
        }
      }
    }
  });
  out.worst_shortfall_m = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < out.starts.size(); ++i) {
    const AdversarialStart& a = out.starts[i];
    out.evaluations += a.evaluations;
    out.optimistic += optimistic[i];
    if (a.worst_shortfall_m > out.worst_shortfall_m) {
      out.worst_shortfall_m = a.worst_shortfall_m;
      out.worst = a.worst;
    }
  }
  return out;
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

namespace craned::safety {

OverPredictionStats over_prediction_stats(const std::vector<double>& errors_m,
                                          const std::vector<double>& actual_m) {
  OverPredictionStats st;
  if (errors_m.empty() || errors_m.size() != actual_m.size()) return st;
  std::vector<double> ratio(errors_m.size());
  for (std::size_t i = 0; i < ratio.size(); ++i) {
    ratio[i] = errors_m[i] / std::max(0.005, 0.03 * actual_m[i]);
  }
  const ErrorStats r = error_stats(ratio);
  st.median_ratio = r.median_m;
  st.p95_ratio = r.p95_m;
  st.target_met = st.median_ratio <= 1.0 && st.p95_ratio <= 2.0;
  return st;
}

}  // namespace craned::safety
