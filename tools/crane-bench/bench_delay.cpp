// Google Benchmark of the delay compensation the control cycle runs before
// each solve (daemon/core DelayCompensator): one zero-order-hold step over an
// arbitrary time (zoh_step), and a typical cycle's work: x, v carried 6 ms
// from the drive's stamp and theta, theta_dot 5 ms from the encoder's to the
// cycle, then 4 ms on to the actuation time, across a force change.
// Baseline in the same run: BM_FixedPeriodStep, one step of the discrete model
// precomputed for a fixed period (s' = A s + B u, what a fixed-step observer
// costs); zoh_step must build A and B for an arbitrary dt first.
#include <benchmark/benchmark.h>

#include "craned/daemon/delay_compensator.hpp"
#include "craned/model/linear_model.hpp"

namespace craned::bench {
namespace {

constexpr drivers::TimeNs kMs = 1'000'000;

void BM_ZohStep(benchmark::State& state) {
  const LinearModel c = linearise(CraneParams{});
  double dt = 0.0037;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dt);
    const LinearModel d = zoh_step(c, dt);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_ZohStep)->Unit(benchmark::kNanosecond);

void BM_FixedPeriodStep(benchmark::State& state) {
  const LinearModel d = zoh_step(linearise(CraneParams{}), 0.0037);
  State s = make_state(0.5, 0.28, 0.015, -0.02);
  double u = 1.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(u);
    const State next = d.A * s + d.B * u;
    benchmark::DoNotOptimize(next);
  }
}
BENCHMARK(BM_FixedPeriodStep)->Unit(benchmark::kNanosecond);

void BM_CompensateOneCycle(benchmark::State& state) {
  daemon::DelayCompensationConfig config;
  config.actuation_delay_s = 0.004;
  daemon::DelayCompensator dc(CraneParams{}, config);
  drivers::TimeNs now = 1000 * kMs;
  for (int k = 0; k < 8; ++k) dc.record(now - (8 - k) * 50 * kMs, 0.5 * k);
  const State measured = make_state(0.5, 0.28, 0.015, -0.02);
  for (auto _ : state) {
    const State at_cycle = dc.align(measured, now - 6 * kMs, now - 5 * kMs, now);
    const State at_act = dc.carry(at_cycle, now, dc.acting_time(now));
    benchmark::DoNotOptimize(at_act);
  }
}
BENCHMARK(BM_CompensateOneCycle)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace craned::bench
