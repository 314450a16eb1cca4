// crane-bench: benchmarks of craned's real-time computations.
//
//   crane-bench --reference   the reference QP closed loop (see
//                             reference_loop.hpp); prints one JSON object:
//                             {"median_us", "p99_us", "max_us",
//                              "max_violation", "max_iterations"}
//   crane-bench --reference-baselines
//                             the same loop with two baselines solved on
//                             every problem in the same process, interleaved:
//                             a solver without warm start ("cold") and the
//                             unconstrained solve x = -H^-1 g (Cholesky);
//                             prints one JSON object: {"solves",
//                             "warm_median_us", "warm_p99_us", "cold_median_us",
//                             "cold_p99_us", "cold_max_iterations",
//                             "cold_max_difference", "unconstrained_median_us",
//                             "unconstrained_p99_us", "warm_to_unconstrained_median",
//                             "warm_to_unconstrained_p99", "cold_to_warm_median",
//                             "cold_to_warm_p99"}
//   crane-bench [gbench args] Google Benchmark (BM_Reference, and the
//                             controller, delay-compensation and recorder
//                             benchmarks when built)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "craned/json/json.hpp"
#include "craned/tools/cli.hpp"
#include "reference_loop.hpp"

namespace craned::bench {
namespace {

/// Nearest-rank percentile of sorted samples, 0 < p <= 100.
double percentile(const std::vector<double>& sorted, double p) {
  const auto rank =
      static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(sorted.size())));
  return sorted[std::max<std::size_t>(rank, 1) - 1];
}

int run_reference() {
  ReferenceLoop loop;
  std::vector<double> times_us;
  times_us.reserve(ReferenceLoop::kEpisodes * ReferenceLoop::kStepsPerEpisode);
  double max_violation = 0.0;
  int max_iterations = 0;
  for (int episode = 0; episode < ReferenceLoop::kEpisodes; ++episode) {
    loop.start_episode();
    for (int step = 0; step < ReferenceLoop::kStepsPerEpisode; ++step) {
      const SolveSample sample = loop.step();
      if (sample.status != qp::QpStatus::kSolved) {
        std::fprintf(stderr, "crane-bench: episode %d step %d: QP %s\n", episode, step,
                     qp::to_string(sample.status));
        return 1;
      }
      times_us.push_back(sample.solve_us);
      max_violation = std::max(max_violation, sample.violation);
      max_iterations = std::max(max_iterations, sample.iterations);
    }
  }
  std::sort(times_us.begin(), times_us.end());
  json::Json j;
  j["median_us"] = json::number(percentile(times_us, 50.0));
  j["p99_us"] = json::number(percentile(times_us, 99.0));
  j["max_us"] = json::number(times_us.back());
  j["max_violation"] = json::number(max_violation);
  j["max_iterations"] = max_iterations;
  std::printf("%s\n", json::dump(j).c_str());
  return 0;
}

int run_reference_baselines() {
  ReferenceLoop loop;
  std::vector<double> warm, cold, free;
  const std::size_t n = ReferenceLoop::kEpisodes * ReferenceLoop::kStepsPerEpisode;
  warm.reserve(n);
  cold.reserve(n);
  free.reserve(n);
  int cold_max_iterations = 0;
  double cold_max_difference = 0.0;
  for (int episode = 0; episode < ReferenceLoop::kEpisodes; ++episode) {
    loop.start_episode();
    for (int step = 0; step < ReferenceLoop::kStepsPerEpisode; ++step) {
      BaselineSample b;
      const SolveSample sample = loop.step(&b);
      if (sample.status != qp::QpStatus::kSolved || b.cold_status != qp::QpStatus::kSolved) {
        std::fprintf(stderr, "crane-bench: episode %d step %d: QP %s (cold: %s)\n", episode, step,
                     qp::to_string(sample.status), qp::to_string(b.cold_status));
        return 1;
      }
      warm.push_back(sample.solve_us);
      cold.push_back(b.cold_us);
      free.push_back(b.unconstrained_us);
      cold_max_iterations = std::max(cold_max_iterations, b.cold_iterations);
      cold_max_difference = std::max(cold_max_difference, b.cold_difference);
    }
  }
  for (auto* v : {&warm, &cold, &free}) std::sort(v->begin(), v->end());
  const double wm = percentile(warm, 50.0), w99 = percentile(warm, 99.0);
  const double cm = percentile(cold, 50.0), c99 = percentile(cold, 99.0);
  const double fm = percentile(free, 50.0), f99 = percentile(free, 99.0);
  std::printf(
      "{\"solves\": %zu, \"warm_median_us\": %.3f, \"warm_p99_us\": %.3f, "
      "\"cold_median_us\": %.3f, \"cold_p99_us\": %.3f, \"cold_max_iterations\": %d, "
      "\"cold_max_difference\": %.3e, \"unconstrained_median_us\": %.3f, "
      "\"unconstrained_p99_us\": %.3f, \"warm_to_unconstrained_median\": %.2f, "
      "\"warm_to_unconstrained_p99\": %.2f, \"cold_to_warm_median\": %.2f, "
      "\"cold_to_warm_p99\": %.2f}\n",
      warm.size(), wm, w99, cm, c99, cold_max_iterations, cold_max_difference, fm, f99, wm / fm,
      w99 / f99, cm / wm, c99 / w99);
  return 0;
}

}  // namespace
}  // namespace craned::bench

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--version") == 0) {
      std::printf("%s\n", craned::version::version_line("crane-bench").c_str());
      return 0;
    }
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf(
          "crane-bench: benchmarks of the QP solver, the controllers' step, the delay\n"
          "compensation and the recorder (Google Benchmark).\n"
          "Usage: crane-bench [--reference | --reference-baselines | --version | BENCHMARK "
          "OPTIONS]\n"
          "\n"
          "Options:\n"
          "  --reference            the reference MPC problem: warm/cold solves against the\n"
          "                         unconstrained solve in the same process (docs/qp.md); no\n"
          "                         other arguments\n"
          "  --reference-baselines  the baselines of --reference; no other arguments\n"
          "  --version              print the version (project version and git describe) and exit\n"
          "  --benchmark_filter=RE, --benchmark_repetitions=N, ...: Google Benchmark's options\n"
          "                         (below)\n"
          "\n%s\n",
          craned::tools::exit_codes_text(
              {{0, "the benchmarks ran"}, {1, "a reference run failed"}, {2, "bad arguments"}})
              .c_str());
      std::fflush(stdout);
      break;  // benchmark::Initialize prints its own flags and exits 0
    }
    const bool reference = std::strcmp(argv[i], "--reference") == 0;
    const bool baselines = std::strcmp(argv[i], "--reference-baselines") == 0;
    if (!reference && !baselines) continue;
    if (argc != 2) {
      std::fprintf(stderr, "crane-bench: %s takes no other arguments\n", argv[i]);
      return 2;
    }
    return reference ? craned::bench::run_reference() : craned::bench::run_reference_baselines();
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
