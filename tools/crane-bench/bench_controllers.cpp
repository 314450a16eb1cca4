// Google Benchmark of each controller's step() in a warm closed loop: the
// controller's own braking (or positioning move) on the nonlinear plant is
// recorded once, then replayed state by state, restarting the manoeuvre at
// its end, so every timed step() sees the warm start of the real loop.
// Counters report the QP size (variables, rows) and the mean QP iterations.
// The settings are config/crane.yaml's (found from this file's path), else
// the built-in defaults, which are the same.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "craned/controllers/braking_mpc.hpp"
#include "craned/controllers/crane_file.hpp"
#include "craned/controllers/factory.hpp"
#include "craned/controllers/fast_positioning_mpc.hpp"
#include "craned/controllers/paper_braking_mpc.hpp"
#include "craned/controllers/positioning_mpc.hpp"
#include "craned/model/plant.hpp"

namespace craned::bench {
namespace {

struct Settings {
  CraneParams crane;
  ControllersConfig controllers;
};

const Settings& settings() {
  static const Settings s = [] {
    Settings out;
    std::string file = __FILE__;
    file = file.substr(0, file.rfind('/')) + "/../../config/crane.yaml";
    try {
      const CraneFile crane = load_crane_file(file);
      out.crane = crane.crane;
      out.controllers = *crane.controllers;
    } catch (const config::ConfigError&) {
      // Not built from the source tree: the defaults equal crane.yaml.
    }
    return out;
  }();
  return s;
}

/// The states a controller sees in its own closed loop, until it reports rest.
std::vector<State> record(Controller& c, const State& initial, NominalController* nominal) {
  const CraneParams& crane = settings().crane;
  const NonlinearPlant plant(crane);
  if (nominal != nullptr) nominal->set_target(1.8);
  std::vector<State> states;
  State s = initial;
  c.start(s, 0.0);
  for (int k = 0; k < 400; ++k) {
    states.push_back(s);
    const double f = c.step(s, k * crane.period_s);
    if (c.last_step().at_rest) break;
    s = plant.step(s, f, crane.period_s);
  }
  return states;
}

void qp_counters(benchmark::State& state, const Controller& c) {
  int n = 0, m = 0;
  if (auto* b = dynamic_cast<const BrakingMpc*>(&c)) {
    n = b->qp_variables();
    m = b->qp_constraints();
  } else if (auto* p = dynamic_cast<const PaperBrakingMpc*>(&c)) {
    n = p->qp_variables();
    m = p->qp_constraints();
  } else if (auto* q = dynamic_cast<const PositioningMpc*>(&c)) {
    n = q->qp_variables();
    m = q->qp_constraints();
  } else if (auto* f = dynamic_cast<const FastPositioningMpc*>(&c)) {
    n = f->qp_variables();
    m = f->qp_constraints();
  }
  state.counters["qp_variables"] = n;
  state.counters["qp_rows"] = m;
}

void replay(benchmark::State& state, Controller& c, const std::vector<State>& states) {
  const double T = settings().crane.period_s;
  std::size_t k = 0;
  double iterations = 0.0;
  std::int64_t steps = 0;
  // Every step is also timed on its own (steady_clock), for the p99: the
  // slowest steps (a GOTO, the start of the approach) matter for the cycle.
  std::vector<double> step_us;
  step_us.reserve(1 << 20);
  c.start(states[0], 0.0);
  for (auto _ : state) {
    if (k == states.size()) {
      state.PauseTiming();
      k = 0;
      c.start(states[0], 0.0);
      state.ResumeTiming();
    }
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(c.step(states[k], static_cast<double>(k) * T));
    const auto t1 = std::chrono::steady_clock::now();
    if (step_us.size() < step_us.capacity()) {
      step_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    iterations += c.last_step().qp_iterations;
    ++steps;
    ++k;
  }
  if (!step_us.empty()) {
    std::sort(step_us.begin(), step_us.end());
    state.counters["step_us_p99"] =
        step_us[std::min(step_us.size() - 1, static_cast<std::size_t>(0.99 * step_us.size()))];
  }
  qp_counters(state, c);
  state.counters["mean_qp_iterations"] = steps > 0 ? iterations / static_cast<double>(steps) : 0.0;
  state.counters["loop_steps"] = static_cast<double>(states.size());
}

void BM_BrakingStep(benchmark::State& state, const char* kind) {
  const Settings& s = settings();
  auto c = make_braking_controller(kind, s.crane, s.controllers);
  // Braking from v_max with a swing at the envelope edge, payload behind.
  const State initial = make_state(0.0, s.crane.v_max_mps, -0.0106, 0.02625);
  const std::vector<State> states = record(*c, initial, nullptr);
  replay(state, *c, states);
}

void BM_NominalStep(benchmark::State& state, const char* kind) {
  const Settings& s = settings();
  auto c = make_nominal_controller(kind, s.crane, s.controllers);
  const std::vector<State> states = record(*c, State::Zero(), c.get());
  replay(state, *c, states);
}

BENCHMARK_CAPTURE(BM_BrakingStep, optimal, "optimal")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BrakingStep, paper, "paper")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_BrakingStep, ua, "ua")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_NominalStep, fast, "fast")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_NominalStep, mpc, "mpc")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_NominalStep, ua, "ua")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace craned::bench
