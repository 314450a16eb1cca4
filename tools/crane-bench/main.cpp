// crane-bench: benchmarks of craned's real-time computations.
//
//   crane-bench --reference   the reference QP closed loop (see
//                             reference_loop.hpp); prints one JSON object:
//                             {"median_us", "p99_us", "max_us",
//                              "max_violation", "max_iterations"}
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
#include "reference_loop.hpp"

namespace craned::bench {
namespace {

/// Nearest-rank percentile of sorted samples, 0 < p <= 100.
double percentile(const std::vector<double>& sorted, double p) {
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(sorted.size())));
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

}  // namespace
}  // namespace craned::bench

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--reference") != 0) continue;
    if (argc != 2) {
      std::fprintf(stderr, "crane-bench: --reference takes no other arguments\n");
      return 2;
    }
    return craned::bench::run_reference();
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
