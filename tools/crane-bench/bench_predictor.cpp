// Google Benchmark of the state predictor's predict() (the call the control
// cycle makes every period, safety_cycle.cpp) on the shipped model
// config/safe-distance.yaml (found from this file's path), at random states
// of its envelope (a fixed table of 4096, cycled, so cache behaviour is that
// of scattered look-ups), and of the start-up checks: loading the file with
// its digest, the digest alone, and the physics check at load.
#include <benchmark/benchmark.h>

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "craned/model/crane_params.hpp"
#include "craned/safety/offline/braking_run.hpp"
#include "craned/safety/offline/learned_model_io.hpp"

namespace craned::bench {
namespace {

std::string source_file(const std::string& relative) {
  return std::string(CRANED_BENCH_SOURCE_DIR) + "/" + relative;
}

/// The shipped model, or nullptr (the benchmarks then report an error).
const safety::LearnedModel* shipped_model() {
  static const std::unique_ptr<safety::LearnedModel> m =
      []() -> std::unique_ptr<safety::LearnedModel> {
    try {
      return std::make_unique<safety::LearnedModel>(
          safety::load_learned_model(source_file("config/safe-distance.yaml")));
    } catch (const std::exception&) {
      return nullptr;
    }
  }();
  return m.get();
}

void BM_StatePredict(benchmark::State& state) {
  if (shipped_model() == nullptr || !shipped_model()->state) {
    state.SkipWithError("config/safe-distance.yaml not found or without a state grid");
    return;
  }
  const safety::StatePredictor& p = *shipped_model()->state;
  std::mt19937_64 rng(1);
  std::vector<State> states;
  for (int i = 0; i < 4096; ++i) {
    states.push_back(
        safety::random_state_in(rng, p.envelope(), p.rope_length_m(), p.gravity_mps2()));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const State& s = states[i++ & 4095];
    benchmark::DoNotOptimize(p.predict(s[kV], s[kTheta], s[kThetaDot]));
  }
}
BENCHMARK(BM_StatePredict)->Unit(benchmark::kNanosecond);

void BM_LoadModelWithDigest(benchmark::State& state) {
  if (shipped_model() == nullptr) {
    state.SkipWithError("config/safe-distance.yaml not found");
    return;
  }
  const std::string file = source_file("config/safe-distance.yaml");
  for (auto _ : state) benchmark::DoNotOptimize(safety::load_learned_model(file));
}

// The digest alone (SHA-256 over the canonical text of the model).
void BM_ContentDigest(benchmark::State& state) {
  if (shipped_model() == nullptr) {
    state.SkipWithError("config/safe-distance.yaml not found");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(safety::content_digest(*shipped_model()));
}
BENCHMARK(BM_ContentDigest)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadModelWithDigest)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_PhysicsCheckAtLoad(benchmark::State& state) {
  if (shipped_model() == nullptr) {
    state.SkipWithError("config/safe-distance.yaml not found");
    return;
  }
  const CraneParams crane = load_crane_params(source_file("config/crane.yaml"));
  for (auto _ : state) {
    benchmark::DoNotOptimize(safety::check_learned_physics(*shipped_model(), crane, "bench",
                                                           safety::default_load_physics_check()));
  }
}
BENCHMARK(BM_PhysicsCheckAtLoad)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace craned::bench
