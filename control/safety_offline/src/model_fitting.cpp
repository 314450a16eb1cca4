#include "craned/safety/offline/model_fitting.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>

namespace craned::safety {

SafeDistanceModel fit_safe_distance_model(const std::vector<VelocitySample>& samples,
                                          PolynomialSpec spec) {
  check_velocity_samples(samples, spec);
  const int offset = spec.through_origin ? 1 : 0;
  const int unknowns = spec.degree + 1 - offset;
  const int n = static_cast<int>(samples.size());
  Eigen::MatrixXd V(n, unknowns);
  Eigen::VectorXd y(n);
  for (int r = 0; r < n; ++r) {
    const double v = samples[static_cast<std::size_t>(r)].v_mps;
    for (int c = 0; c < unknowns; ++c) V(r, c) = std::pow(v, c + offset);
    y(r) = samples[static_cast<std::size_t>(r)].payload_reach_m;
  }
  const Eigen::VectorXd a = V.householderQr().solve(y);
  std::vector<double> coefficients(a.data(), a.data() + a.size());

  // The fit without a margin first (a margin that covers anything), then the
  // margin that covers every sample.
  const SafeDistanceModel fit = SafeDistanceModel::from_parts(samples, spec, coefficients,
                                                              std::numeric_limits<double>::max());
  double margin = 0.0;
  for (const VelocitySample& s : samples)
    margin = std::max(margin, s.payload_reach_m - fit.fitted(s.v_mps));
  return SafeDistanceModel::from_parts(samples, spec, std::move(coefficients), margin);
}

namespace {

/// Runs per block of the learning lattice; each block gets a fresh braking
/// controller, so the values do not depend on how blocks meet threads.
constexpr std::size_t kBlockRuns = 256;

/// The grid's values are stored with 9 significant digits (learned_model_io.cpp
/// writes them so): learn_state_predictor() rounds them here, so that the
/// predictor it returns is the one a file loads. Margins round up.
double quantise(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return std::strtod(buf, nullptr);
}
double quantise_up(double x) {
  return quantise(x > 0.0 ? x * (1.0 + 1e-8) : x);
}

double axis_node(double half_width, int n, int i) {
  return -half_width + 2.0 * half_width * i / (n - 1);
}

std::string state_text(double v, double theta, double theta_dot) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "v = %.5g m/s, theta = %.5g rad, theta_dot = %.5g rad/s", v, theta,
                theta_dot);
  return buf;
}

/// Margin of one cell from the residuals e on its (k+1)^3 lattice points,
/// index (a * (k+1) + b) * (k+1) + c: max e + variation_factor x sum over
/// the axes of the largest difference between neighbours + sum over the
/// axes of the largest second difference |e(i) - 2 e(i+1) + e(i+2)|, + extra.
/// The second differences cover a kink of e between lattice points (the
/// closed loop's active set changing): along a line of lattice points with
/// one kink between two of them, e rises above both by at most the second
/// difference across the kink, whatever the slopes (a symmetric kink leaves
/// the first differences near 0; docs/safe-distance.md, section 2).
double cell_margin(const std::vector<double>& e, int k, double variation_factor, double extra) {
  const int m = k + 1;
  auto at = [&](int a, int b, int c) { return e[static_cast<std::size_t>((a * m + b) * m + c)]; };
  double largest = 0.0;
  std::array<double, 3> var{}, curv{};
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) {
      for (int c = 0; c < m; ++c) {
        largest = std::max(largest, at(a, b, c));
        if (a + 1 < m) var[0] = std::max(var[0], std::abs(at(a + 1, b, c) - at(a, b, c)));
        if (b + 1 < m) var[1] = std::max(var[1], std::abs(at(a, b + 1, c) - at(a, b, c)));
        if (c + 1 < m) var[2] = std::max(var[2], std::abs(at(a, b, c + 1) - at(a, b, c)));
        if (a + 2 < m) {
          curv[0] =
              std::max(curv[0], std::abs(at(a, b, c) - 2.0 * at(a + 1, b, c) + at(a + 2, b, c)));
        }
        if (b + 2 < m) {
          curv[1] =
              std::max(curv[1], std::abs(at(a, b, c) - 2.0 * at(a, b + 1, c) + at(a, b + 2, c)));
        }
        if (c + 2 < m) {
          curv[2] =
              std::max(curv[2], std::abs(at(a, b, c) - 2.0 * at(a, b, c + 1) + at(a, b, c + 2)));
        }
      }
    }
  }
  return largest + variation_factor * (var[0] + var[1] + var[2]) + (curv[0] + curv[1] + curv[2]) +
         extra;
}

}  // namespace

namespace {

/// One braking run's results, as learn() keeps them.
struct LatticeRun {
  double reach_m = 0.0, stop_time_s = 0.0, swing_rad = 0.0, reversal_mps = 0.0;
  bool settled = false;
};

/// Runs the braking controller from every state, in `jobs` threads, a fresh
/// controller per block of kBlockRuns (so the values do not depend on jobs).
std::vector<LatticeRun> run_all(const std::vector<State>& states,
                                const BrakingFactory& make_braking, const NonlinearPlant& plant,
                                const BrakingRunSettings& run, int jobs) {
  std::vector<LatticeRun> out(states.size());
  std::atomic<std::size_t> next_block{0};
  std::mutex error_mutex;
  std::string error;
  auto worker = [&]() {
    try {
      for (;;) {
        const std::size_t first = next_block.fetch_add(1) * kBlockRuns;
        if (first >= states.size()) return;
        std::unique_ptr<Controller> braking = make_braking();
        for (std::size_t i = first; i < std::min(states.size(), first + kBlockRuns); ++i) {
          const BrakingRun r = run_braking(*braking, plant, states[i], 0.0, run);
          LatticeRun& o = out[i];
          o.reach_m = quantise(r.sample.payload_reach_m);
          o.stop_time_s = quantise(r.sample.stop_time_s);
          o.swing_rad = quantise_up(r.sample.max_swing_rad);
          // Against the direction of travel: from a moving start only (at +0
          // the controller may brake in the direction of the momentum).
          o.reversal_mps = states[i][kV] > 1e-6 ? r.reversal_mps : 0.0;
          o.settled = r.reach_settled;
        }
      }
    } catch (const std::exception& e) {
      const std::lock_guard<std::mutex> lock(error_mutex);
      if (error.empty()) error = e.what();
      next_block = states.size();  // stop the others
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, jobs); ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (!error.empty()) throw std::runtime_error("state grid learning: " + error);
  for (std::size_t i = 0; i < states.size(); ++i) {
    if (!out[i].settled) {
      const State& s = states[i];
      char buf[120];
      std::snprintf(buf, sizeof buf, " neither came to rest nor settled its reach within %.0f s",
                    run.max_time_s);
      throw std::runtime_error("braking from " + state_text(s[kV], s[kTheta], s[kThetaDot]) + buf +
                               ": the braking controller cannot stop from this part of the "
                               "envelope; learn a smaller one (crane-learn --envelope-theta, "
                               "--envelope-omega)");
    }
  }
  return out;
}

}  // namespace

StatePredictor learn_state_predictor(const BrakingFactory& make_braking, const CraneParams& crane,
                                     const StateEnvelope& envelope, const StateGridSpec& spec,
                                     const BrakingRunSettings& run, int jobs,
                                     StateLearnReport* report) {
  const auto started = std::chrono::steady_clock::now();
  // The geometry first (checks the spec), with placeholder data of the right sizes.
  const int nv = spec.v_nodes, nt = spec.theta_nodes, no = spec.omega_nodes;
  StateGridData data;
  {
    const std::size_t nodes = static_cast<std::size_t>(2 * nv * nt * no);
    const std::size_t cells = static_cast<std::size_t>(2 * (nv - 1) * (nt - 1) * (no - 1));
    data.reach_m.assign(nodes, 0.0);
    data.stop_time_s.assign(nodes, 0.0);
    data.max_swing_rad.assign(nodes, 0.0);
    data.reach_margin_m.assign(cells, spec.reach_extra_m);
    data.stop_time_margin_s.assign(cells, spec.stop_time_extra_s);
  }
  const StatePredictor sp =
      StatePredictor::from_parts(crane.rope_length_m, crane.gravity_mps2, envelope, spec, data);
  const double sqrt_l_over_g = std::sqrt(crane.rope_length_m / crane.gravity_mps2);
  const NonlinearPlant plant(crane);

  // A lattice of resolution q (q sub-intervals per cell edge). Its points are
  // (h, j, b, c): the half of the speed axis (0: v <= -0, 1: v >= +0), the
  // index along it, and the indices along theta and omega.
  auto lattice_state = [&](int q, int h, int j, int b, int c) {
    const int J = q * (nv - 1);
    double v = h == 0 ? -envelope.v_mps + envelope.v_mps * j / J : envelope.v_mps * j / J;
    if (h == 0 && j == J) v = -kZeroSpeedBandMps;
    if (h == 1 && j == 0) v = kZeroSpeedBandMps;
    return make_state(0.0, v, axis_node(envelope.theta_rad, q * (nt - 1) + 1, b),
                      axis_node(envelope.omega_rad, q * (no - 1) + 1, c) / sqrt_l_over_g);
  };
  struct Dims {
    int J, B, C;
    std::size_t index(int h, int j, int b, int c) const {
      return ((static_cast<std::size_t>(h) * static_cast<std::size_t>(J) +
               static_cast<std::size_t>(j)) *
                  static_cast<std::size_t>(B) +
              static_cast<std::size_t>(b)) *
                 static_cast<std::size_t>(C) +
             static_cast<std::size_t>(c);
    }
    std::size_t size() const { return 2 * static_cast<std::size_t>(J) * B * C; }
  };

  // 1. The check lattice (resolution k) of every cell.
  const int k = spec.check_refinement;
  const Dims coarse{k * (nv - 1) + 1, k * (nt - 1) + 1, k * (no - 1) + 1};
  std::vector<State> states;
  states.reserve(coarse.size());
  for (int h = 0; h < 2; ++h) {
    for (int j = 0; j < coarse.J; ++j) {
      for (int b = 0; b < coarse.B; ++b) {
        for (int c = 0; c < coarse.C; ++c) states.push_back(lattice_state(k, h, j, b, c));
      }
    }
  }
  const std::vector<LatticeRun> runs = run_all(states, make_braking, plant, run, jobs);
  double reversal = 0.0, swing = 0.0;
  for (const LatticeRun& r : runs) {
    reversal = std::max(reversal, r.reversal_mps);
    swing = std::max(swing, r.swing_rad);
  }

  // Nodes: the lattice points on multiples of k. Node iv is (half, index).
  const auto node_half = [&](int iv) { return iv < nv ? 0 : 1; };
  const auto node_j = [&](int iv) { return iv < nv ? iv : iv - nv; };
  for (int iv = 0; iv < sp.v_node_count(); ++iv) {
    for (int it = 0; it < nt; ++it) {
      for (int io = 0; io < no; ++io) {
        const LatticeRun& r = runs[coarse.index(node_half(iv), k * node_j(iv), k * it, k * io)];
        const std::size_t to = sp.node_index(iv, it, io);
        data.reach_m[to] = r.reach_m;
        data.stop_time_s[to] = r.stop_time_s;
        data.max_swing_rad[to] = r.swing_rad;
      }
    }
  }

  // 2. Cell margins from the residuals on each cell's lattice points (the
  //    coarse interpolant of the nodes, each side of v = 0 on its own).
  const StatePredictor nodes_only =
      StatePredictor::from_parts(crane.rope_length_m, crane.gravity_mps2, envelope, spec, data);
  const int m = k + 1;
  std::vector<double> e_reach(static_cast<std::size_t>(m * m * m)), e_stop(e_reach.size());
  double largest_error = 0.0;
  for (int iv = 0; iv < sp.v_cell_count(); ++iv) {
    const int lower = sp.v_cell_node(iv), h = node_half(lower), j0 = k * node_j(lower);
    for (int it = 0; it < nt - 1; ++it) {
      for (int io = 0; io < no - 1; ++io) {
        const std::size_t cell = sp.cell_index(iv, it, io);
        for (int a = 0; a < m; ++a) {
          for (int b = 0; b < m; ++b) {
            for (int c = 0; c < m; ++c) {
              const std::array<double, 3> f = {static_cast<double>(a) / k,
                                               static_cast<double>(b) / k,
                                               static_cast<double>(c) / k};
              const LatticeRun& r = runs[coarse.index(h, j0 + a, k * it + b, k * io + c)];
              const std::size_t e = static_cast<std::size_t>((a * m + b) * m + c);
              e_reach[e] = r.reach_m - nodes_only.reach_in_cell(cell, f);
              e_stop[e] = r.stop_time_s - nodes_only.stop_time_in_cell(cell, f);
              largest_error = std::max(largest_error, e_reach[e]);
            }
          }
        }
        data.reach_margin_m[cell] =
            quantise_up(cell_margin(e_reach, k, spec.variation_factor, spec.reach_extra_m));
        data.stop_time_margin_s[cell] =
            quantise_up(cell_margin(e_stop, k, spec.variation_factor, spec.stop_time_extra_s));
      }
    }
  }

  // 3. Refinement of the rough cells, level by level. Points are named on
  //    one global lattice of resolution Q = k 2^depth per cell edge (so a
  //    level-L block of edge S = Q / 2^(L-1) has its 27 nodes at steps S/2
  //    and its sub-cells' check lattices at steps S/(2k) >= 1); the runs
  //    are kept by point, the coarse lattice's among them.
  const int depth =
      (spec.refine_above_m > 0.0 && k % 2 == 0) ? spec.refine_depth : 0;  // (checked by from_parts)
  const int Q = k << depth;
  const std::uint64_t QJ = static_cast<std::uint64_t>(Q * (nv - 1) + 1),
                      QB = static_cast<std::uint64_t>(Q * (nt - 1) + 1),
                      QC = static_cast<std::uint64_t>(Q * (no - 1) + 1);
  auto key = [&](int h, int j, int b, int c) {
    return ((static_cast<std::uint64_t>(h) * QJ + static_cast<std::uint64_t>(j)) * QB +
            static_cast<std::uint64_t>(b)) *
               QC +
           static_cast<std::uint64_t>(c);
  };
  std::unordered_map<std::uint64_t, double> reach_at;
  {
    const int step = Q / k;
    for (int h = 0; h < 2; ++h) {
      for (int j = 0; j < coarse.J; ++j) {
        for (int b = 0; b < coarse.B; ++b) {
          for (int c = 0; c < coarse.C; ++c) {
            reach_at[key(h, j * step, b * step, c * step)] = runs[coarse.index(h, j, b, c)].reach_m;
          }
        }
      }
    }
  }
  struct Region {
    int h, j, b, c;  ///< lower corner on the Q lattice
    int size;        ///< edge on the Q lattice
    int parent;      ///< parent block (-1: a coarse cell)
    int slot;        ///< parent's sub-cell (or the coarse cell index)
  };
  std::vector<Region> level_regions;
  for (int iv = 0; iv < sp.v_cell_count() && depth > 0; ++iv) {
    const int lower = sp.v_cell_node(iv);
    for (int it = 0; it < nt - 1; ++it) {
      for (int io = 0; io < no - 1; ++io) {
        const std::size_t cell = sp.cell_index(iv, it, io);
        double corner = 0.0;
        for (int d = 0; d < 8; ++d) {
          corner = std::max(
              corner,
              data.reach_m[sp.node_index(lower + (d >> 2), it + ((d >> 1) & 1), io + (d & 1))]);
        }
        if (data.reach_margin_m[cell] >
            std::max(spec.refine_above_m, spec.refine_fraction * corner)) {
          level_regions.push_back(
              {node_half(lower), Q * node_j(lower), Q * it, Q * io, Q, -1, static_cast<int>(cell)});
        }
      }
    }
  }
  std::vector<int>& refined = data.refined_cells;
  refined.clear();
  for (const Region& r : level_regions) refined.push_back(r.slot);
  data.sub_reach_m.clear();
  data.sub_reach_margin_m.clear();
  data.sub_children.clear();
  int refinement_runs = 0;
  for (int level = 1; level <= depth && !level_regions.empty(); ++level) {
    // The runs this level needs: every check-lattice point of every sub-cell.
    std::vector<std::uint64_t> needed;
    std::vector<std::array<int, 4>> needed_at;
    for (const Region& r : level_regions) {
      const int step = r.size / (2 * k);
      for (int a = 0; a <= 2 * k; ++a) {
        for (int b = 0; b <= 2 * k; ++b) {
          for (int c = 0; c <= 2 * k; ++c) {
            const std::array<int, 4> at = {r.h, r.j + a * step, r.b + b * step, r.c + c * step};
            const std::uint64_t id = key(at[0], at[1], at[2], at[3]);
            if (reach_at.count(id)) continue;
            reach_at[id] = -1.0;  // reserved (dedupe)
            needed.push_back(id);
            needed_at.push_back(at);
          }
        }
      }
    }
    std::vector<State> fine_states;
    fine_states.reserve(needed_at.size());
    for (const auto& at : needed_at)
      fine_states.push_back(lattice_state(Q, at[0], at[1], at[2], at[3]));
    const std::vector<LatticeRun> fine_runs = run_all(fine_states, make_braking, plant, run, jobs);
    refinement_runs += static_cast<int>(fine_runs.size());
    for (std::size_t i = 0; i < fine_runs.size(); ++i) {
      reach_at[needed[i]] = fine_runs[i].reach_m;
      reversal = std::max(reversal, fine_runs[i].reversal_mps);
      swing = std::max(swing, fine_runs[i].swing_rad);
    }
    // The blocks of this level: nodes, sub-cell margins, the next level.
    std::vector<Region> next;
    for (const Region& r : level_regions) {
      const int blk = static_cast<int>(data.sub_reach_m.size() / 27);
      if (r.parent >= 0) data.sub_children[static_cast<std::size_t>(8 * r.parent + r.slot)] = blk;
      const int half = r.size / 2, step = r.size / (2 * k);
      auto reach_of = [&](int a, int b, int c) {  // offsets in Q units from the corner
        return reach_at.at(key(r.h, r.j + a, r.b + b, r.c + c));
      };
      double sub[27];
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
          for (int c = 0; c < 3; ++c)
            sub[(a * 3 + b) * 3 + c] = reach_of(a * half, b * half, c * half);
        }
      }
      data.sub_reach_m.insert(data.sub_reach_m.end(), sub, sub + 27);
      for (int i = 0; i < 8; ++i) data.sub_children.push_back(-1);
      for (int si = 0; si < 8; ++si) {
        const int sa = si >> 2, sb = (si >> 1) & 1, sc = si & 1;
        double corner = 0.0;
        for (int d = 0; d < 8; ++d) {
          corner =
              std::max(corner, sub[((sa + (d >> 2)) * 3 + sb + ((d >> 1) & 1)) * 3 + sc + (d & 1)]);
        }
        for (int a = 0; a < m; ++a) {
          for (int b = 0; b < m; ++b) {
            for (int c = 0; c < m; ++c) {
              // Trilinear in the sub-cell from its 8 sub-nodes.
              const double f[3] = {static_cast<double>(a) / k, static_cast<double>(b) / k,
                                   static_cast<double>(c) / k};
              double interpolated = 0.0;
              for (int d = 0; d < 8; ++d) {
                const int da = d >> 2, db = (d >> 1) & 1, dc = d & 1;
                interpolated += (da ? f[0] : 1.0 - f[0]) * (db ? f[1] : 1.0 - f[1]) *
                                (dc ? f[2] : 1.0 - f[2]) *
                                sub[((sa + da) * 3 + sb + db) * 3 + sc + dc];
              }
              const double actual =
                  reach_of(sa * half + a * step, sb * half + b * step, sc * half + c * step);
              e_reach[static_cast<std::size_t>((a * m + b) * m + c)] = actual - interpolated;
            }
          }
        }
        const double margin =
            quantise_up(cell_margin(e_reach, k, spec.variation_factor, spec.reach_extra_m));
        data.sub_reach_margin_m.push_back(margin);
        if (level < depth &&
            margin > std::max(spec.refine_above_m, spec.refine_fraction * corner)) {
          next.push_back({r.h, r.j + sa * half, r.b + sb * half, r.c + sc * half, half, blk, si});
        }
      }
    }
    level_regions = std::move(next);
  }
  data.reversal_mps = quantise_up(reversal);
  data.largest_swing_rad = quantise_up(swing);
  StatePredictor learned = StatePredictor::from_parts(crane.rope_length_m, crane.gravity_mps2,
                                                      envelope, spec, std::move(data));
  const StateGridData& dd = learned.data();
  if (report) {
    report->lattice_runs = static_cast<int>(runs.size());
    report->refined_cells = static_cast<int>(dd.refined_cells.size());
    report->refinement_blocks = static_cast<int>(dd.sub_reach_m.size() / 27);
    report->refinement_runs = refinement_runs;
    // The margin each coarse cell applies on average (refined: its blocks' leaves).
    std::vector<double> margins = dd.reach_margin_m;
    for (std::size_t blk = 0; blk < dd.refined_cells.size(); ++blk) {
      // Mean over the leaves, each weighted by its volume (8^-level).
      std::function<double(int)> mean = [&](int b) {
        double sum = 0.0;
        for (int i = 0; i < 8; ++i) {
          const int child = dd.sub_children[static_cast<std::size_t>(8 * b + i)];
          sum +=
              child >= 0 ? mean(child) : dd.sub_reach_margin_m[static_cast<std::size_t>(8 * b + i)];
        }
        return sum / 8.0;
      };
      margins[static_cast<std::size_t>(dd.refined_cells[blk])] = mean(static_cast<int>(blk));
    }
    std::sort(margins.begin(), margins.end());
    report->largest_reach_margin_m = margins.back();
    report->median_reach_margin_m = margins[margins.size() / 2];
    report->largest_lattice_error_m = largest_error;
    report->largest_stop_margin_s =
        *std::max_element(dd.stop_time_margin_s.begin(), dd.stop_time_margin_s.end());
    report->largest_swing_rad = swing;
    report->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
  return learned;
}

State random_state_in(std::mt19937_64& rng, const StateEnvelope& envelope, double rope_length_m,
                      double gravity_mps2) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double v = unit(rng) * envelope.v_mps;
  const double theta = unit(rng) * envelope.theta_rad;
  const double omega = unit(rng) * envelope.omega_rad;
  return make_state(0.0, v, theta, omega / std::sqrt(rope_length_m / gravity_mps2));
}

}  // namespace craned::safety
