// What it costs the controllers' models to follow the rope length from the
// hoist (issue 15, docs/control.md "Rope length from the hoist"), over the
// hoist range 1 m .. 8 m of the lab crane (config/crane.yaml's crane):
//
//   BM_HoistModelZoh          linearise(crane, l) + zoh_step over T: the 4x4
//                             model for the length of this cycle, computed
//                             in the cycle (fixed-size, allocation-free);
//   BM_HoistModelInterpolate  the same model by linear interpolation in a
//                             grid precomputed at start-up (cells of 0.05 m);
//                             counter max_rel_error: the grid's worst
//                             relative error against the exact ZOH at the
//                             cells' midpoints;
//   BM_HoistRecondense        predict_blocked() for the braking MPC's
//                             blocking at length l: re-condensing the
//                             prediction (allocates: not for the cycle);
//   BM_HoistBrakingMpcSetup   a whole BrakingMpc (condensed QP and its
//                             factorisation) for a crane of length l: what
//                             one grid cell of precomputed controllers costs
//                             at start-up.
// The last two with the horizon derived from the crane (block_lengths
// empty: it follows the swing period of each length; the fixed 80 periods
// of crane.yaml are too short for the long ropes); counter mean_horizon.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <string>
#include <vector>

#include "craned/controllers/braking_mpc.hpp"
#include "craned/controllers/crane_file.hpp"
#include "craned/model/linear_model.hpp"

namespace craned::bench {
namespace {

constexpr double kMinLength_m = 1.0, kMaxLength_m = 8.0, kCell_m = 0.05;

struct HoistSettings {
  CraneParams crane;
  BrakingMpcConfig braking;
};

const HoistSettings& hoist_settings() {
  static const HoistSettings s = [] {
    HoistSettings out;
    std::string file = __FILE__;
    file = file.substr(0, file.rfind('/')) + "/../../config/crane.yaml";
    try {
      const CraneFile crane = load_crane_file(file);
      out.crane = crane.crane;
      out.braking = crane.controllers->braking_mpc;
    } catch (const config::ConfigError&) {
      // Not built from the source tree: the defaults equal crane.yaml.
    }
    out.braking.block_lengths.clear();  // derived per length
    return out;
  }();
  return s;
}

/// 64 rope lengths spread over the range (cycled).
std::vector<double> lengths() {
  std::vector<double> l;
  for (int i = 0; i < 64; ++i) {
    l.push_back(kMinLength_m + (kMaxLength_m - kMinLength_m) * ((i * 37) % 64) / 63.0);
  }
  return l;
}

LinearModel exact(const CraneParams& p, double l) {
  return zoh_step(linearise(p, l), p.period_s);
}

class Grid {
 public:
  explicit Grid(const CraneParams& p) {
    for (double l = kMinLength_m; l <= kMaxLength_m + 1e-9; l += kCell_m)
      cells_.push_back(exact(p, l));
  }
  LinearModel at(double l) const {
    const double u = (l - kMinLength_m) / kCell_m;
    const auto i = static_cast<std::size_t>(
        std::clamp(std::floor(u), 0.0, static_cast<double>(cells_.size() - 2)));
    const double w = u - static_cast<double>(i);
    LinearModel m;
    m.A = (1.0 - w) * cells_[i].A + w * cells_[i + 1].A;
    m.B = (1.0 - w) * cells_[i].B + w * cells_[i + 1].B;
    return m;
  }
  std::size_t size() const { return cells_.size(); }

 private:
  std::vector<LinearModel> cells_;
};

void BM_HoistModelZoh(benchmark::State& state) {
  const CraneParams& p = hoist_settings().crane;
  const std::vector<double> l = lengths();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(exact(p, l[i++ & 63]));
}
BENCHMARK(BM_HoistModelZoh)->Unit(benchmark::kNanosecond);

void BM_HoistModelInterpolate(benchmark::State& state) {
  const CraneParams& p = hoist_settings().crane;
  const Grid grid(p);
  const std::vector<double> l = lengths();
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(grid.at(l[i++ & 63]));
  double worst = 0.0;
  for (double m = kMinLength_m + 0.5 * kCell_m; m < kMaxLength_m; m += kCell_m) {
    const LinearModel e = exact(p, m), g = grid.at(m);
    worst = std::max(worst, (g.A - e.A).cwiseAbs().maxCoeff() / e.A.cwiseAbs().maxCoeff());
    worst = std::max(worst, (g.B - e.B).cwiseAbs().maxCoeff() / e.B.cwiseAbs().maxCoeff());
  }
  state.counters["max_rel_error"] = worst;
  state.counters["cells"] = static_cast<double>(grid.size());
}
BENCHMARK(BM_HoistModelInterpolate)->Unit(benchmark::kNanosecond);

void BM_HoistRecondense(benchmark::State& state) {
  const HoistSettings& s = hoist_settings();
  const std::vector<double> l = lengths();
  std::vector<std::vector<int>> blocks;
  double horizon = 0.0;
  for (double length : l) {
    CraneParams c = s.crane;
    c.rope_length_m = length;
    blocks.push_back(BrakingMpc::block_lengths(c, s.braking));
    for (int b : blocks.back()) horizon += b;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & 63;
    benchmark::DoNotOptimize(predict_blocked(exact(s.crane, l[k]), blocks[k]));
  }
  state.counters["mean_horizon"] = horizon / static_cast<double>(l.size());
}
BENCHMARK(BM_HoistRecondense)->Unit(benchmark::kMicrosecond);

void BM_HoistBrakingMpcSetup(benchmark::State& state) {
  const HoistSettings& s = hoist_settings();
  const std::vector<double> l = lengths();
  std::size_t i = 0;
  for (auto _ : state) {
    CraneParams c = s.crane;
    c.rope_length_m = l[i++ & 63];
    try {
      BrakingMpc mpc(c, s.braking);
      benchmark::DoNotOptimize(&mpc);
    } catch (const std::exception& e) {
      state.SkipWithError(e.what());
      return;
    }
  }
}
BENCHMARK(BM_HoistBrakingMpcSetup)->Unit(benchmark::kMillisecond)->Iterations(16);

}  // namespace
}  // namespace craned::bench
