#include "craned/safety/state_predictor.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <unordered_map>

#include "craned/model/plant.hpp"

namespace craned::safety {
namespace {

/// Runs per block of the learning lattice; each block gets a fresh braking
/// controller, so the values do not depend on how blocks meet threads.
constexpr std::size_t kBlockRuns = 256;

/// The grid's values are stored with 9 significant digits (learned_model.cpp
/// writes them so): learn() rounds them here, so that the predictor it
/// returns is the one a file loads. Margins round up.
double quantise(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return std::strtod(buf, nullptr);
}
double quantise_up(double x) { return quantise(x > 0.0 ? x * (1.0 + 1e-8) : x); }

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
/// index (a * (k+1) + b) * (k+1) + c.
double cell_margin(const std::vector<double>& e, int k, double variation_factor, double extra) {
  const int m = k + 1;
  auto at = [&](int a, int b, int c) { return e[static_cast<std::size_t>((a * m + b) * m + c)]; };
  double largest = 0.0, var_a = 0.0, var_b = 0.0, var_c = 0.0;
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) {
      for (int c = 0; c < m; ++c) {
        largest = std::max(largest, at(a, b, c));
        if (a + 1 < m) var_a = std::max(var_a, std::abs(at(a + 1, b, c) - at(a, b, c)));
        if (b + 1 < m) var_b = std::max(var_b, std::abs(at(a, b + 1, c) - at(a, b, c)));
        if (c + 1 < m) var_c = std::max(var_c, std::abs(at(a, b, c + 1) - at(a, b, c)));
      }
    }
  }
  return largest + variation_factor * (var_a + var_b + var_c) + extra;
}

}  // namespace

// --- geometry -----------------------------------------------------------

double StatePredictor::node_v(int iv) const {
  const int h = spec_.v_nodes;
  if (iv < h) return -envelope_.v_mps + envelope_.v_mps * iv / (h - 1);
  return envelope_.v_mps * (iv - h) / (h - 1);
}
double StatePredictor::node_theta(int it) const {
  return axis_node(envelope_.theta_rad, spec_.theta_nodes, it);
}
double StatePredictor::node_omega(int io) const {
  return axis_node(envelope_.omega_rad, spec_.omega_nodes, io);
}

State StatePredictor::node_state(int iv, int it, int io) const {
  double v = node_v(iv);
  if (iv == spec_.v_nodes - 1) v = -kZeroSpeedBandMps;
  if (iv == spec_.v_nodes) v = kZeroSpeedBandMps;
  return make_state(0.0, v, node_theta(it), node_omega(io) / sqrt_l_over_g_);
}

State StatePredictor::sub_node_state(int block, int a, int b, int c) const {
  const std::size_t blk = static_cast<std::size_t>(block);
  const int cell = block_cell_[blk];
  const int no = spec_.omega_nodes - 1, nt = spec_.theta_nodes - 1;
  const int io = cell % no, it = (cell / no) % nt, iv = v_cell_node(cell / (no * nt));
  const double size = block_size_[blk];
  auto at = [&](double lo, double hi, int axis, int i) {
    return lo + (block_origin_[blk][static_cast<std::size_t>(axis)] + 0.5 * size * i) * (hi - lo);
  };
  double v = at(node_v(iv), node_v(iv + 1), 0, a);
  if (iv == spec_.v_nodes && v <= 0.0) v = kZeroSpeedBandMps;        // the +0 plane
  if (iv + 1 == spec_.v_nodes - 1 && v >= 0.0) v = -kZeroSpeedBandMps;  // the -0 plane
  return make_state(0.0, v, at(node_theta(it), node_theta(it + 1), 1, b),
                    at(node_omega(io), node_omega(io + 1), 2, c) / sqrt_l_over_g_);
}

std::size_t StatePredictor::node_index(int iv, int it, int io) const {
  return (static_cast<std::size_t>(iv) * static_cast<std::size_t>(spec_.theta_nodes) +
          static_cast<std::size_t>(it)) *
             static_cast<std::size_t>(spec_.omega_nodes) +
         static_cast<std::size_t>(io);
}

std::size_t StatePredictor::cell_index(int iv, int it, int io) const {
  return (static_cast<std::size_t>(iv) * static_cast<std::size_t>(spec_.theta_nodes - 1) +
          static_cast<std::size_t>(it)) *
             static_cast<std::size_t>(spec_.omega_nodes - 1) +
         static_cast<std::size_t>(io);
}

int StatePredictor::node_count() const { return v_node_count() * spec_.theta_nodes * spec_.omega_nodes; }
int StatePredictor::cell_count() const {
  return v_cell_count() * (spec_.theta_nodes - 1) * (spec_.omega_nodes - 1);
}

StatePredictor::Locate StatePredictor::locate(double v_mps, double theta_rad,
                                              double theta_dot_radps, int v_side) const {
  const double x[3] = {v_mps, theta_rad, sqrt_l_over_g_ * theta_dot_radps};
  const double half[3] = {envelope_.v_mps, envelope_.theta_rad, envelope_.omega_rad};
  const int n[3] = {spec_.v_nodes, spec_.theta_nodes, spec_.omega_nodes};
  const std::uint8_t bit[3] = {kSpeedOutside, kSwingAngleOutside, kSwingRateOutside};
  Locate l{};
  l.outside = kInsideEnvelope;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(x[a]) > half[a]) l.outside = static_cast<std::uint8_t>(l.outside | bit[a]);
  }
  // Speed: one half of the axis, [-v, -0] or [+0, v], each with v_nodes nodes.
  const bool negative = v_side < 0 || (v_side == 0 && v_mps < 0.0);
  {
    const int h = n[0];
    const double u = std::clamp((negative ? v_mps + half[0] : v_mps) / half[0] * (h - 1), 0.0,
                                static_cast<double>(h - 1));
    const int i = std::min(static_cast<int>(u), h - 2);
    l.f[0] = u - i;
    l.node[0] = negative ? i : h + i;
    l.cell[0] = negative ? i : h - 1 + i;
  }
  for (int a = 1; a < 3; ++a) {
    const double u = std::clamp((x[a] + half[a]) / (2.0 * half[a]) * (n[a] - 1), 0.0,
                                static_cast<double>(n[a] - 1));
    l.node[a] = l.cell[a] = std::min(static_cast<int>(u), n[a] - 2);
    l.f[a] = u - l.node[a];
  }
  return l;
}

double StatePredictor::blend(const std::vector<double>& nodes, const Locate& at) const {
  double acc = 0.0;
  for (int dv = 0; dv < 2; ++dv) {
    const double wv = dv ? at.f[0] : 1.0 - at.f[0];
    for (int dt = 0; dt < 2; ++dt) {
      const double wt = dt ? at.f[1] : 1.0 - at.f[1];
      for (int dom = 0; dom < 2; ++dom) {
        const double wo = dom ? at.f[2] : 1.0 - at.f[2];
        acc += wv * wt * wo * nodes[node_index(at.node[0] + dv, at.node[1] + dt, at.node[2] + dom)];
      }
    }
  }
  return acc;
}

double StatePredictor::refined_reach(int b, const double f[3], bool margin) const {
  double g[3] = {f[0], f[1], f[2]};
  int j[3] = {0, 0, 0};
  // Descend to the block whose sub-cell holds the state: j is the sub-cell,
  // g the fractions in it (which are the fractions in its child block).
  for (int level = 1;; ++level) {
    for (int a = 0; a < 3; ++a) {
      const double u = 2.0 * g[a];
      j[a] = std::min(static_cast<int>(u), 1);
      g[a] = u - j[a];
    }
    const int child =
        data_.sub_children[static_cast<std::size_t>(b) * 8 + static_cast<std::size_t>((j[0] * 2 + j[1]) * 2 + j[2])];
    if (child < 0 || level >= kMaxRefineDepth) break;  // (from_parts refuses deeper trees)
    b = child;
  }
  const std::size_t base = static_cast<std::size_t>(b) * 27;
  double acc = 0.0;
  for (int dv = 0; dv < 2; ++dv) {
    const double wv = dv ? g[0] : 1.0 - g[0];
    for (int dt = 0; dt < 2; ++dt) {
      const double wt = dt ? g[1] : 1.0 - g[1];
      for (int dom = 0; dom < 2; ++dom) {
        const double wo = dom ? g[2] : 1.0 - g[2];
        acc += wv * wt * wo *
               data_.sub_reach_m[base + static_cast<std::size_t>(((j[0] + dv) * 3 + j[1] + dt) * 3 + j[2] + dom)];
      }
    }
  }
  if (margin) {
    acc += data_.sub_reach_margin_m[static_cast<std::size_t>(b) * 8 +
                                    static_cast<std::size_t>((j[0] * 2 + j[1]) * 2 + j[2])];
  }
  return acc;
}

std::uint8_t StatePredictor::envelope_exit(double v_mps, double theta_rad,
                                           double theta_dot_radps) const {
  if (!std::isfinite(v_mps) || !std::isfinite(theta_rad) || !std::isfinite(theta_dot_radps)) {
    return kNotFinite;
  }
  return locate(v_mps, theta_rad, theta_dot_radps).outside;
}

// --- prediction ---------------------------------------------------------

StatePrediction StatePredictor::predict_side(double v_mps, double theta_rad,
                                             double theta_dot_radps, int v_side, bool margins) const {
  StatePrediction p;
  const Locate l = locate(v_mps, theta_rad, theta_dot_radps, v_side);
  p.outside = l.outside;
  p.in_envelope = l.outside == kInsideEnvelope;
  const std::size_t c = cell_index(l.cell[0], l.cell[1], l.cell[2]);
  p.cell = static_cast<int>(c);
  p.region = cell_region_[c];
  const int refined = cell_refined_[c];
  p.reach_m = refined >= 0 ? refined_reach(refined, l.f, margins) : blend(data_.reach_m, l);
  p.stop_time_s = blend(data_.stop_time_s, l);
  if (margins) {
    p.region_margin_m = region_margin_m_[static_cast<std::size_t>(p.region)];
    p.reach_m = std::max(0.0, p.reach_m + (refined >= 0 ? 0.0 : data_.reach_margin_m[c])) + p.region_margin_m;
    p.stop_time_s = std::max(0.0, p.stop_time_s + data_.stop_time_margin_s[c]);
  }
  return p;
}

namespace {
/// Inside the zero band both halves apply: the larger value, with the cell of the larger reach.
StatePrediction larger(const StatePrediction& a, const StatePrediction& b) {
  StatePrediction p = a.reach_m >= b.reach_m ? a : b;
  p.stop_time_s = std::max(a.stop_time_s, b.stop_time_s);
  return p;
}
}  // namespace

StatePrediction StatePredictor::interpolate(double v_mps, double theta_rad,
                                            double theta_dot_radps) const {
  if (!std::isfinite(v_mps) || !std::isfinite(theta_rad) || !std::isfinite(theta_dot_radps)) {
    StatePrediction p;
    p.in_envelope = false;
    p.outside = kNotFinite;
    p.reach_m = max_reach_m_;
    p.stop_time_s = max_stop_s_;
    return p;
  }
  if (std::abs(v_mps) <= kZeroSpeedBandMps) {  // both node planes at 0 (learned at -/+ the band)
    return larger(predict_side(0.0, theta_rad, theta_dot_radps, -1, false),
                  predict_side(0.0, theta_rad, theta_dot_radps, 1, false));
  }
  return predict_side(v_mps, theta_rad, theta_dot_radps, 0, false);
}

StatePrediction StatePredictor::predict(double v_mps, double theta_rad,
                                        double theta_dot_radps) const {
  if (!std::isfinite(v_mps) || !std::isfinite(theta_rad) || !std::isfinite(theta_dot_radps)) {
    StatePrediction p = interpolate(v_mps, theta_rad, theta_dot_radps);
    p.region_margin_m = max_region_margin_m_;  // the largest prediction of the envelope
    p.reach_m += p.region_margin_m;
    return p;
  }
  if (std::abs(v_mps) <= kZeroSpeedBandMps) {
    return larger(predict_side(0.0, theta_rad, theta_dot_radps, -1, true),
                  predict_side(0.0, theta_rad, theta_dot_radps, 1, true));
  }
  return predict_side(v_mps, theta_rad, theta_dot_radps, 0, true);
}

// --- regions ------------------------------------------------------------

int StatePredictor::region_of(double v_mps, double theta_rad, double theta_dot_radps) const {
  if (!std::isfinite(v_mps) || !std::isfinite(theta_rad) || !std::isfinite(theta_dot_radps)) return -1;
  const Locate l = locate(v_mps, theta_rad, theta_dot_radps);
  return cell_region_[cell_index(l.cell[0], l.cell[1], l.cell[2])];
}

RegionBounds StatePredictor::region_bounds(int region) const {
  RegionBounds b{};
  if (region < 0 || region >= region_count()) return b;
  const int ro = region % spec_.region_omega;
  const int rt = (region / spec_.region_omega) % spec_.region_theta;
  const int rv = region / (spec_.region_omega * spec_.region_theta);
  // Cells of band r along an axis with c cells: those with i * R / c == r;
  // `node(i)` is the coordinate of node i, `lower(i)` the lower node of cell i.
  auto band = [](int r, int bands, int cells, auto lower, auto node, double& lo, double& hi) {
    int first = -1, last = -1;
    for (int i = 0; i < cells; ++i) {
      if (i * bands / cells == r) {
        if (first < 0) first = i;
        last = i;
      }
    }
    lo = node(lower(first));
    hi = node(lower(last) + 1);
  };
  const auto same = [](int i) { return i; };
  band(rv, spec_.region_v, v_cell_count(), [this](int i) { return v_cell_node(i); },
       [this](int i) { return node_v(i); }, b.v_lo_mps, b.v_hi_mps);
  band(rt, spec_.region_theta, spec_.theta_nodes - 1, same, [this](int i) { return node_theta(i); },
       b.theta_lo_rad, b.theta_hi_rad);
  band(ro, spec_.region_omega, spec_.omega_nodes - 1, same, [this](int i) { return node_omega(i); },
       b.omega_lo_rad, b.omega_hi_rad);
  return b;
}

double StatePredictor::region_margin_m(int region) const {
  if (region < 0 || region >= region_count()) return 0.0;
  return region_margin_m_[static_cast<std::size_t>(region)];
}

bool StatePredictor::widen_region(int region, double margin_m) {
  if (region < 0 || region >= region_count() || !std::isfinite(margin_m) || margin_m < 0.0) {
    return false;
  }
  double& m = region_margin_m_[static_cast<std::size_t>(region)];
  m = std::max(m, margin_m);
  max_region_margin_m_ = std::max(max_region_margin_m_, m);
  return true;
}

void StatePredictor::reset_region_margins() {
  std::fill(region_margin_m_.begin(), region_margin_m_.end(), 0.0);
  max_region_margin_m_ = 0.0;
}

// --- construction -------------------------------------------------------

void StatePredictor::check_and_finish() {
  const StateGridSpec& g = spec_;
  if (g.v_nodes < 2 || g.theta_nodes < 2 || g.omega_nodes < 2) {
    throw std::invalid_argument("state grid needs >= 2 nodes on every axis");
  }
  if (g.check_refinement < 1) throw std::invalid_argument("state grid: check_refinement must be >= 1");
  if (g.refine_depth < 0 || g.refine_depth > kMaxRefineDepth) {
    throw std::invalid_argument("state grid: refine_depth must be in [0, " + std::to_string(kMaxRefineDepth) +
                                "], got " + std::to_string(g.refine_depth));
  }
  if (!(g.variation_factor >= 0.0) || !(g.reach_extra_m >= 0.0) || !(g.stop_time_extra_s >= 0.0) ||
      !std::isfinite(g.variation_factor + g.reach_extra_m + g.stop_time_extra_s)) {
    throw std::invalid_argument("state grid: variation_factor and the extras must be finite and >= 0");
  }
  if (g.region_v < 1 || g.region_v > 2 * (g.v_nodes - 1) || g.region_theta < 1 ||
      g.region_theta > g.theta_nodes - 1 || g.region_omega < 1 || g.region_omega > g.omega_nodes - 1) {
    throw std::invalid_argument("state grid: each region count must be in [1, cells along that axis]");
  }
  if (!(envelope_.v_mps > 0.0) || !(envelope_.theta_rad > 0.0) || !(envelope_.omega_rad > 0.0) ||
      !std::isfinite(envelope_.v_mps + envelope_.theta_rad + envelope_.omega_rad)) {
    throw std::invalid_argument("state envelope: every half-width must be finite and > 0");
  }
  if (!(sqrt_l_over_g_ > 0.0) || !std::isfinite(sqrt_l_over_g_)) {
    throw std::invalid_argument("state grid: rope length and gravity must be > 0");
  }
  const std::size_t nodes = static_cast<std::size_t>(node_count());
  const std::size_t cells = static_cast<std::size_t>(cell_count());
  auto sized = [](const std::vector<double>& v, std::size_t n, const char* what) {
    if (v.size() != n) {
      throw std::invalid_argument(std::string("state grid: expected ") + std::to_string(n) + " " +
                                  what + " values, got " + std::to_string(v.size()));
    }
  };
  sized(data_.reach_m, nodes, "reach_m (one per node)");
  sized(data_.stop_time_s, nodes, "stop_time_s (one per node)");
  sized(data_.max_swing_rad, nodes, "max_swing_rad (one per node)");
  sized(data_.reach_margin_m, cells, "reach_margin_m (one per cell)");
  sized(data_.stop_time_margin_s, cells, "stop_time_margin_s (one per cell)");
  auto non_negative = [](const std::vector<double>& v, double floor, const char* what) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i]) || v[i] < floor) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "state grid: %s[%zu] = %.9g must be finite and >= %.9g", what, i,
                      v[i], floor);
        throw std::invalid_argument(buf);
      }
    }
  };
  non_negative(data_.reach_m, 0.0, "reach_m");
  non_negative(data_.stop_time_s, 0.0, "stop_time_s");
  non_negative(data_.max_swing_rad, 0.0, "max_swing_rad");
  // Every cell margin includes the extra: one below it was not learned so.
  non_negative(data_.reach_margin_m, g.reach_extra_m * (1.0 - 1e-9), "reach_margin_m");
  non_negative(data_.stop_time_margin_s, g.stop_time_extra_s * (1.0 - 1e-9), "stop_time_margin_s");
  if (!std::isfinite(data_.reversal_mps) || data_.reversal_mps < 0.0 ||
      !std::isfinite(data_.largest_swing_rad) || data_.largest_swing_rad < 0.0) {
    throw std::invalid_argument("state grid: reversal_mps and largest_swing_rad must be finite and >= 0");
  }
  // Refined cells: ascending, in range, with 27 sub-nodes and 8 sub-margins each.
  cell_refined_.assign(cells, -1);
  for (std::size_t b = 0; b < data_.refined_cells.size(); ++b) {
    const int c = data_.refined_cells[b];
    if (c < 0 || static_cast<std::size_t>(c) >= cells || (b > 0 && c <= data_.refined_cells[b - 1])) {
      throw std::invalid_argument("state grid: refined_cells must be ascending cell indices in [0, " +
                                  std::to_string(cells) + "), got " + std::to_string(c) + " at " +
                                  std::to_string(b));
    }
    cell_refined_[static_cast<std::size_t>(c)] = static_cast<int>(b);
  }
  if (data_.sub_reach_m.size() % 27 != 0 || data_.sub_reach_m.size() / 27 < data_.refined_cells.size()) {
    throw std::invalid_argument("state grid: sub_reach_m must hold 27 values per block, at least one "
                                "block per refined cell, got " + std::to_string(data_.sub_reach_m.size()));
  }
  const std::size_t blocks = data_.sub_reach_m.size() / 27;
  sized(data_.sub_reach_margin_m, 8 * blocks, "sub_reach_margin_m (8 per block)");
  if (data_.sub_children.size() != 8 * blocks) {
    throw std::invalid_argument("state grid: expected " + std::to_string(8 * blocks) +
                                " sub_children values (8 per block), got " +
                                std::to_string(data_.sub_children.size()));
  }
  non_negative(data_.sub_reach_m, 0.0, "sub_reach_m");
  non_negative(data_.sub_reach_margin_m, g.reach_extra_m * (1.0 - 1e-9), "sub_reach_margin_m");
  // The blocks form a tree below the refined cells: children later than
  // their parent, every block below the first level named exactly once,
  // at most kMaxRefineDepth levels.
  block_level_.assign(blocks, 0);
  block_cell_.assign(blocks, -1);
  block_origin_.assign(blocks, {0.0, 0.0, 0.0});
  block_size_.assign(blocks, 1.0);
  for (std::size_t b = 0; b < data_.refined_cells.size(); ++b) {
    block_level_[b] = 1;
    block_cell_[b] = data_.refined_cells[b];
  }
  for (std::size_t b = 0; b < blocks; ++b) {
    if (block_level_[b] == 0) {
      throw std::invalid_argument("state grid: block " + std::to_string(b) + " is not reached from a refined cell");
    }
    for (int i = 0; i < 8; ++i) {
      const int child = data_.sub_children[8 * b + static_cast<std::size_t>(i)];
      if (child < 0) continue;
      if (static_cast<std::size_t>(child) <= b || static_cast<std::size_t>(child) >= blocks ||
          static_cast<std::size_t>(child) < data_.refined_cells.size() ||
          block_level_[static_cast<std::size_t>(child)] != 0 || block_level_[b] >= kMaxRefineDepth) {
        throw std::invalid_argument("state grid: sub_children[" + std::to_string(8 * b + static_cast<std::size_t>(i)) +
                                    "] = " + std::to_string(child) +
                                    " is not a later, unused block within the depth limit");
      }
      const std::size_t c = static_cast<std::size_t>(child);
      block_level_[c] = block_level_[b] + 1;
      block_cell_[c] = block_cell_[b];
      block_size_[c] = 0.5 * block_size_[b];
      block_origin_[c] = {block_origin_[b][0] + block_size_[c] * (i >> 2),
                          block_origin_[b][1] + block_size_[c] * ((i >> 1) & 1),
                          block_origin_[b][2] + block_size_[c] * (i & 1)};
    }
  }

  cell_region_.assign(cells, 0);
  max_reach_m_ = 0.0;
  max_stop_s_ = 0.0;
  const int cv = v_cell_count(), ct = g.theta_nodes - 1, co = g.omega_nodes - 1;
  for (int iv = 0; iv < cv; ++iv) {
    for (int it = 0; it < ct; ++it) {
      for (int io = 0; io < co; ++io) {
        const std::size_t c = cell_index(iv, it, io);
        const int rv = iv * g.region_v / cv, rt = it * g.region_theta / ct, ro = io * g.region_omega / co;
        cell_region_[c] = (rv * g.region_theta + rt) * g.region_omega + ro;
        double corner_reach = 0.0, corner_stop = 0.0;
        for (int d = 0; d < 8; ++d) {
          const std::size_t n = node_index(v_cell_node(iv) + (d >> 2), it + ((d >> 1) & 1), io + (d & 1));
          corner_reach = std::max(corner_reach, data_.reach_m[n]);
          corner_stop = std::max(corner_stop, data_.stop_time_s[n]);
        }
        if (cell_refined_[c] < 0) max_reach_m_ = std::max(max_reach_m_, corner_reach + data_.reach_margin_m[c]);
        max_stop_s_ = std::max(max_stop_s_, corner_stop + data_.stop_time_margin_s[c]);
      }
    }
  }
  for (std::size_t b = 0; b < blocks; ++b) {  // every block, a bound on its cells' predictions
    const auto first = data_.sub_reach_m.begin() + static_cast<std::ptrdiff_t>(27 * b);
    const auto margins = data_.sub_reach_margin_m.begin() + static_cast<std::ptrdiff_t>(8 * b);
    max_reach_m_ = std::max(max_reach_m_, *std::max_element(first, first + 27) +
                                              *std::max_element(margins, margins + 8));
  }
  region_margin_m_.assign(static_cast<std::size_t>(region_count()), 0.0);
  max_region_margin_m_ = 0.0;
}

StatePredictor StatePredictor::from_parts(double rope_length_m, double gravity_mps2,
                                          const StateEnvelope& envelope, const StateGridSpec& spec,
                                          StateGridData data) {
  StatePredictor sp;
  sp.rope_length_m_ = rope_length_m;
  sp.gravity_mps2_ = gravity_mps2;
  sp.sqrt_l_over_g_ = std::sqrt(rope_length_m / gravity_mps2);
  sp.envelope_ = envelope;
  sp.spec_ = spec;
  sp.data_ = std::move(data);
  sp.check_and_finish();
  return sp;
}

namespace {

/// One braking run's results, as learn() keeps them.
struct LatticeRun {
  double reach_m = 0.0, stop_time_s = 0.0, swing_rad = 0.0, reversal_mps = 0.0;
  bool settled = false;
};

/// Runs the braking controller from every state, in `jobs` threads, a fresh
/// controller per block of kBlockRuns (so the values do not depend on jobs).
std::vector<LatticeRun> run_all(const std::vector<State>& states,
                                const StatePredictor::BrakingFactory& make_braking,
                                const NonlinearPlant& plant, const BrakingRunSettings& run, int jobs) {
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

StatePredictor StatePredictor::learn(const BrakingFactory& make_braking, const CraneParams& crane,
                                     const StateEnvelope& envelope, const StateGridSpec& spec,
                                     const BrakingRunSettings& run, int jobs,
                                     StateLearnReport* report) {
  const auto started = std::chrono::steady_clock::now();
  // Validate the geometry first (with placeholder data of the right sizes).
  StatePredictor sp;
  sp.rope_length_m_ = crane.rope_length_m;
  sp.gravity_mps2_ = crane.gravity_mps2;
  sp.sqrt_l_over_g_ = std::sqrt(crane.rope_length_m / crane.gravity_mps2);
  sp.envelope_ = envelope;
  sp.spec_ = spec;
  const std::size_t nodes = static_cast<std::size_t>(sp.node_count());
  const std::size_t cells = static_cast<std::size_t>(sp.cell_count());
  sp.data_.reach_m.assign(nodes, 0.0);
  sp.data_.stop_time_s.assign(nodes, 0.0);
  sp.data_.max_swing_rad.assign(nodes, 0.0);
  sp.data_.reach_margin_m.assign(cells, spec.reach_extra_m);
  sp.data_.stop_time_margin_s.assign(cells, spec.stop_time_extra_s);
  sp.check_and_finish();
  const NonlinearPlant plant(crane);

  // A lattice of resolution q (q sub-intervals per cell edge). Its points are
  // (h, j, b, c): the half of the speed axis (0: v <= -0, 1: v >= +0), the
  // index along it, and the indices along theta and omega.
  const int nv = spec.v_nodes, nt = spec.theta_nodes, no = spec.omega_nodes;
  auto lattice_state = [&](int q, int h, int j, int b, int c) {
    const int J = q * (nv - 1);
    double v = h == 0 ? -envelope.v_mps + envelope.v_mps * j / J : envelope.v_mps * j / J;
    if (h == 0 && j == J) v = -kZeroSpeedBandMps;
    if (h == 1 && j == 0) v = kZeroSpeedBandMps;
    return make_state(0.0, v, axis_node(envelope.theta_rad, q * (nt - 1) + 1, b),
                      axis_node(envelope.omega_rad, q * (no - 1) + 1, c) / sp.sqrt_l_over_g_);
  };
  struct Dims {
    int J, B, C;
    std::size_t index(int h, int j, int b, int c) const {
      return ((static_cast<std::size_t>(h) * static_cast<std::size_t>(J) + static_cast<std::size_t>(j)) *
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
        sp.data_.reach_m[to] = r.reach_m;
        sp.data_.stop_time_s[to] = r.stop_time_s;
        sp.data_.max_swing_rad[to] = r.swing_rad;
      }
    }
  }

  // 2. Cell margins from the residuals on each cell's lattice points.
  const int m = k + 1;
  std::vector<double> e_reach(static_cast<std::size_t>(m * m * m)), e_stop(e_reach.size());
  double largest_error = 0.0;
  for (int iv = 0; iv < sp.v_cell_count(); ++iv) {
    const int lower = sp.v_cell_node(iv), h = node_half(lower), j0 = k * node_j(lower);
    for (int it = 0; it < nt - 1; ++it) {
      for (int io = 0; io < no - 1; ++io) {
        Locate l{};
        l.node[0] = lower;
        l.node[1] = l.cell[1] = it;
        l.node[2] = l.cell[2] = io;
        l.cell[0] = iv;
        for (int a = 0; a < m; ++a) {
          for (int b = 0; b < m; ++b) {
            for (int c = 0; c < m; ++c) {
              l.f[0] = static_cast<double>(a) / k;
              l.f[1] = static_cast<double>(b) / k;
              l.f[2] = static_cast<double>(c) / k;
              const LatticeRun& r = runs[coarse.index(h, j0 + a, k * it + b, k * io + c)];
              const std::size_t e = static_cast<std::size_t>((a * m + b) * m + c);
              e_reach[e] = r.reach_m - sp.blend(sp.data_.reach_m, l);
              e_stop[e] = r.stop_time_s - sp.blend(sp.data_.stop_time_s, l);
              largest_error = std::max(largest_error, e_reach[e]);
            }
          }
        }
        const std::size_t cell = sp.cell_index(iv, it, io);
        sp.data_.reach_margin_m[cell] =
            quantise_up(cell_margin(e_reach, k, spec.variation_factor, spec.reach_extra_m));
        sp.data_.stop_time_margin_s[cell] =
            quantise_up(cell_margin(e_stop, k, spec.variation_factor, spec.stop_time_extra_s));
      }
    }
  }

  // 3. Refinement of the rough cells, level by level. Points are named on
  //    one global lattice of resolution Q = k 2^depth per cell edge (so a
  //    level-L block of edge S = Q / 2^(L-1) has its 27 nodes at steps S/2
  //    and its sub-cells' check lattices at steps S/(2k) >= 1); the runs
  //    are kept by point, the coarse lattice's among them.
  const int depth = (spec.refine_above_m > 0.0 && k % 2 == 0) ? spec.refine_depth : 0;
  const int Q = k << depth;
  const std::uint64_t QJ = static_cast<std::uint64_t>(Q * (nv - 1) + 1), QB = static_cast<std::uint64_t>(Q * (nt - 1) + 1),
                      QC = static_cast<std::uint64_t>(Q * (no - 1) + 1);
  auto key = [&](int h, int j, int b, int c) {
    return ((static_cast<std::uint64_t>(h) * QJ + static_cast<std::uint64_t>(j)) * QB + static_cast<std::uint64_t>(b)) * QC +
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
          corner = std::max(corner, sp.data_.reach_m[sp.node_index(lower + (d >> 2), it + ((d >> 1) & 1), io + (d & 1))]);
        }
        if (sp.data_.reach_margin_m[cell] > std::max(spec.refine_above_m, spec.refine_fraction * corner)) {
          level_regions.push_back({node_half(lower), Q * node_j(lower), Q * it, Q * io, Q, -1, static_cast<int>(cell)});
        }
      }
    }
  }
  std::vector<int>& refined = sp.data_.refined_cells;
  refined.clear();
  for (const Region& r : level_regions) refined.push_back(r.slot);
  sp.data_.sub_reach_m.clear();
  sp.data_.sub_reach_margin_m.clear();
  sp.data_.sub_children.clear();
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
    for (const auto& at : needed_at) fine_states.push_back(lattice_state(Q, at[0], at[1], at[2], at[3]));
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
      const int blk = static_cast<int>(sp.data_.sub_reach_m.size() / 27);
      if (r.parent >= 0) sp.data_.sub_children[static_cast<std::size_t>(8 * r.parent + r.slot)] = blk;
      const int half = r.size / 2, step = r.size / (2 * k);
      auto reach_of = [&](int a, int b, int c) {  // offsets in Q units from the corner
        return reach_at.at(key(r.h, r.j + a, r.b + b, r.c + c));
      };
      double sub[27];
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
          for (int c = 0; c < 3; ++c) sub[(a * 3 + b) * 3 + c] = reach_of(a * half, b * half, c * half);
        }
      }
      sp.data_.sub_reach_m.insert(sp.data_.sub_reach_m.end(), sub, sub + 27);
      for (int i = 0; i < 8; ++i) sp.data_.sub_children.push_back(-1);
      for (int si = 0; si < 8; ++si) {
        const int sa = si >> 2, sb = (si >> 1) & 1, sc = si & 1;
        double corner = 0.0;
        for (int d = 0; d < 8; ++d) {
          corner = std::max(corner, sub[((sa + (d >> 2)) * 3 + sb + ((d >> 1) & 1)) * 3 + sc + (d & 1)]);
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
                interpolated += (da ? f[0] : 1.0 - f[0]) * (db ? f[1] : 1.0 - f[1]) * (dc ? f[2] : 1.0 - f[2]) *
                                sub[((sa + da) * 3 + sb + db) * 3 + sc + dc];
              }
              const double actual = reach_of(sa * half + a * step, sb * half + b * step, sc * half + c * step);
              e_reach[static_cast<std::size_t>((a * m + b) * m + c)] = actual - interpolated;
            }
          }
        }
        const double margin = quantise_up(cell_margin(e_reach, k, spec.variation_factor, spec.reach_extra_m));
        sp.data_.sub_reach_margin_m.push_back(margin);
        if (level < depth && margin > std::max(spec.refine_above_m, spec.refine_fraction * corner)) {
          next.push_back({r.h, r.j + sa * half, r.b + sb * half, r.c + sc * half, half, blk, si});
        }
      }
    }
    level_regions = std::move(next);
  }
  sp.data_.reversal_mps = quantise_up(reversal);
  sp.data_.largest_swing_rad = quantise_up(swing);
  sp.check_and_finish();
  if (report) {
    report->lattice_runs = static_cast<int>(runs.size());
    report->refined_cells = static_cast<int>(refined.size());
    report->refinement_blocks = static_cast<int>(sp.data_.sub_reach_m.size() / 27);
    report->refinement_runs = refinement_runs;
    // The margin each coarse cell applies on average (refined: its blocks' leaves).
    std::vector<double> margins = sp.data_.reach_margin_m;
    for (std::size_t blk = 0; blk < refined.size(); ++blk) {
      // Mean over the leaves, each weighted by its volume (8^-level).
      std::function<double(int)> mean = [&](int b) {
        double sum = 0.0;
        for (int i = 0; i < 8; ++i) {
          const int child = sp.data_.sub_children[static_cast<std::size_t>(8 * b + i)];
          sum += child >= 0 ? mean(child) : sp.data_.sub_reach_margin_m[static_cast<std::size_t>(8 * b + i)];
        }
        return sum / 8.0;
      };
      margins[static_cast<std::size_t>(refined[blk])] = mean(static_cast<int>(blk));
    }
    std::sort(margins.begin(), margins.end());
    report->largest_reach_margin_m = margins.back();
    report->median_reach_margin_m = margins[margins.size() / 2];
    report->largest_lattice_error_m = largest_error;
    report->largest_stop_margin_s =
        *std::max_element(sp.data_.stop_time_margin_s.begin(), sp.data_.stop_time_margin_s.end());
    report->largest_swing_rad = swing;
    report->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
  return sp;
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
