// BM_Reference: one QP solve of the reference closed loop per iteration,
// timed manually around the solve call (the state update is not counted).
#include <benchmark/benchmark.h>

#include "reference_loop.hpp"

namespace craned::bench {
namespace {

void BM_Reference(benchmark::State& state) {
  ReferenceLoop loop;
  int step = 0;
  int max_iterations = 0;
  for (auto _ : state) {
    if (step == ReferenceLoop::kStepsPerEpisode) {
      loop.start_episode();
      step = 0;
    }
    const SolveSample sample = loop.step();
    if (sample.status != qp::QpStatus::kSolved) {
      state.SkipWithError(qp::to_string(sample.status));
      break;
    }
    state.SetIterationTime(sample.solve_us * 1e-6);
    max_iterations = std::max(max_iterations, sample.iterations);
    ++step;
  }
  state.counters["max_iterations"] = max_iterations;
}
BENCHMARK(BM_Reference)->UseManualTime()->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace craned::bench
