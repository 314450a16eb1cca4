#include "craned/safety/state_predictor.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace craned::safety {
namespace {

double axis_node(double half_width, int n, int i) {
  return -half_width + 2.0 * half_width * i / (n - 1);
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
  if (iv == spec_.v_nodes && v <= 0.0) v = kZeroSpeedBandMps;           // the +0 plane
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

int StatePredictor::node_count() const {
  return v_node_count() * spec_.theta_nodes * spec_.omega_nodes;
}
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
    const double tolerance = a == 0 ? speed_tolerance_mps_ : 0.0;  // set_speed_tolerance()
    if (std::abs(x[a]) > half[a] + tolerance) {
      l.outside = static_cast<std::uint8_t>(l.outside | bit[a]);
    }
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

StatePredictor::Locate StatePredictor::locate_in_cell(std::size_t cell,
                                                      const std::array<double, 3>& f) const {
  const int co = spec_.omega_nodes - 1, ct = spec_.theta_nodes - 1;
  const int c = static_cast<int>(cell);
  Locate l{};
  l.cell[0] = c / (co * ct);
  l.cell[1] = l.node[1] = (c / co) % ct;
  l.cell[2] = l.node[2] = c % co;
  l.node[0] = v_cell_node(l.cell[0]);
  for (int a = 0; a < 3; ++a) l.f[a] = f[static_cast<std::size_t>(a)];
  return l;
}

double StatePredictor::reach_in_cell(std::size_t cell, const std::array<double, 3>& f) const {
  return blend(data_.reach_m, locate_in_cell(cell, f));
}

double StatePredictor::stop_time_in_cell(std::size_t cell, const std::array<double, 3>& f) const {
  return blend(data_.stop_time_s, locate_in_cell(cell, f));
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
    const int child = data_.sub_children[static_cast<std::size_t>(b) * 8 +
                                         static_cast<std::size_t>((j[0] * 2 + j[1]) * 2 + j[2])];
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
               data_.sub_reach_m[base + static_cast<std::size_t>(((j[0] + dv) * 3 + j[1] + dt) * 3 +
                                                                 j[2] + dom)];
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

StatePrediction StatePredictor::predict_side(double v_mps, double theta_rad, double theta_dot_radps,
                                             int v_side, bool margins) const {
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
    p.reach_m = std::max(0.0, p.reach_m + (refined >= 0 ? 0.0 : data_.reach_margin_m[c])) +
                p.region_margin_m;
    p.region_stop_time_margin_s = region_stop_time_margin_s_[static_cast<std::size_t>(p.region)];
    p.stop_time_s =
        std::max(0.0, p.stop_time_s + data_.stop_time_margin_s[c]) + p.region_stop_time_margin_s;
    // Within the speed tolerance beyond the box (set_speed_tolerance()):
    // the edge cell's value extrapolated with twice the steepest slope of the
    // edge node layer.
    const double excess_mps = std::abs(v_mps) - envelope_.v_mps;
    if (p.in_envelope && excess_mps > 0.0) {
      const std::size_t k = l.node[0] < spec_.v_nodes ? 0 : 1;
      p.reach_m += 2.0 * edge_reach_slope_[k] * excess_mps;
      p.stop_time_s += 2.0 * edge_stop_slope_[k] * excess_mps;
    }
  }
  return p;
}

void StatePredictor::set_speed_tolerance(double tolerance_mps) {
  const double dv_mps = envelope_.v_mps / (spec_.v_nodes - 1);
  if (!std::isfinite(tolerance_mps) || tolerance_mps < 0.0 || tolerance_mps > 0.25 * dv_mps) {
    throw std::invalid_argument("envelope_speed_tolerance_mps = " + std::to_string(tolerance_mps) +
                                ": must be in [0, a quarter of the model's speed node spacing = " +
                                std::to_string(0.25 * dv_mps) +
                                " m/s] (beyond, the extrapolation is not argued)");
  }
  speed_tolerance_mps_ = tolerance_mps;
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
    p.region_stop_time_margin_s = max_region_stop_time_margin_s_;
    p.stop_time_s += p.region_stop_time_margin_s;
    return p;
  }
  if (std::abs(v_mps) <= kZeroSpeedBandMps) {
    return larger(predict_side(0.0, theta_rad, theta_dot_radps, -1, true),
                  predict_side(0.0, theta_rad, theta_dot_radps, 1, true));
  }
  return predict_side(v_mps, theta_rad, theta_dot_radps, 0, true);
}

StatePrediction StatePredictor::bound_over_box(const std::array<double, 3>& lo,
                                               const std::array<double, 3>& hi) const {
  StatePrediction p;
  for (std::size_t a = 0; a < 3; ++a) {
    if (!std::isfinite(lo[a]) || !std::isfinite(hi[a]) || !(lo[a] <= hi[a])) {
      p = predict(std::nan(""), 0.0, 0.0);  // the largest prediction of the envelope
      return p;
    }
  }
  const double half[3] = {envelope_.v_mps, envelope_.theta_rad, envelope_.omega_rad};
  const std::uint8_t bit[3] = {kSpeedOutside, kSwingAngleOutside, kSwingRateOutside};
  for (std::size_t a = 0; a < 3; ++a) {
    const double scale = a == 2 ? sqrt_l_over_g_ : 1.0;
    if (std::abs(lo[a] * scale) > half[a] || std::abs(hi[a] * scale) > half[a])
      p.outside = static_cast<std::uint8_t>(p.outside | bit[a]);
  }
  p.in_envelope = p.outside == kInsideEnvelope;
  // The cells each axis range meets (clamped to the box of the envelope).
  auto cells = [](double x_lo, double x_hi, double origin, double width, int n, int& first,
                  int& last) {
    auto cell = [&](double x) {
      const double u = std::clamp((x - origin) / width * (n - 1), 0.0, static_cast<double>(n - 1));
      return std::min(static_cast<int>(u), n - 2);
    };
    first = cell(x_lo);
    last = cell(x_hi);
  };
  int t0 = 0, t1 = 0, o0 = 0, o1 = 0;
  cells(lo[1], hi[1], -half[1], 2.0 * half[1], spec_.theta_nodes, t0, t1);
  cells(lo[2] * sqrt_l_over_g_, hi[2] * sqrt_l_over_g_, -half[2], 2.0 * half[2], spec_.omega_nodes,
        o0, o1);
  const int h = spec_.v_nodes;
  int v_ranges[2][2] = {{0, -1}, {0, -1}};  // negative half, positive half (flat v cells)
  if (lo[0] <= kZeroSpeedBandMps) {
    int a = 0, b = 0;
    cells(std::max(lo[0], -half[0]), std::min(hi[0], 0.0), -half[0], half[0], h, a, b);
    v_ranges[0][0] = a;
    v_ranges[0][1] = b;
  }
  if (hi[0] >= -kZeroSpeedBandMps) {
    int a = 0, b = 0;
    cells(std::max(lo[0], 0.0), std::min(hi[0], half[0]), 0.0, half[0], h, a, b);
    v_ranges[1][0] = h - 1 + a;
    v_ranges[1][1] = h - 1 + b;
  }
  p.reach_m = 0.0;
  p.stop_time_s = 0.0;
  for (const auto& vr : v_ranges) {
    for (int iv = vr[0]; iv <= vr[1]; ++iv) {
      for (int it = t0; it <= t1; ++it) {
        for (int io = o0; io <= o1; ++io) {
          const std::size_t c = cell_index(iv, it, io);
          const auto r = static_cast<std::size_t>(cell_region_[c]);
          const double reach = cell_reach_bound_m_[c] + region_margin_m_[r];
          if (reach >= p.reach_m) {
            p.reach_m = reach;
            p.cell = static_cast<int>(c);
            p.region = cell_region_[c];
            p.region_margin_m = region_margin_m_[r];
          }
          p.stop_time_s =
              std::max(p.stop_time_s, cell_stop_bound_s_[c] + region_stop_time_margin_s_[r]);
        }
      }
    }
  }
  return p;
}

// --- regions ------------------------------------------------------------

int StatePredictor::region_of(double v_mps, double theta_rad, double theta_dot_radps) const {
  if (!std::isfinite(v_mps) || !std::isfinite(theta_rad) || !std::isfinite(theta_dot_radps))
    return -1;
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
  band(
      rv, spec_.region_v, v_cell_count(), [this](int i) { return v_cell_node(i); },
      [this](int i) { return node_v(i); }, b.v_lo_mps, b.v_hi_mps);
  band(
      rt, spec_.region_theta, spec_.theta_nodes - 1, same, [this](int i) { return node_theta(i); },
      b.theta_lo_rad, b.theta_hi_rad);
  band(
      ro, spec_.region_omega, spec_.omega_nodes - 1, same, [this](int i) { return node_omega(i); },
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

double StatePredictor::region_stop_time_margin_s(int region) const {
  if (region < 0 || region >= region_count()) return 0.0;
  return region_stop_time_margin_s_[static_cast<std::size_t>(region)];
}

bool StatePredictor::widen_region_stop_time(int region, double margin_s) {
  if (region < 0 || region >= region_count() || !std::isfinite(margin_s) || margin_s < 0.0) {
    return false;
  }
  double& m = region_stop_time_margin_s_[static_cast<std::size_t>(region)];
  m = std::max(m, margin_s);
  max_region_stop_time_margin_s_ = std::max(max_region_stop_time_margin_s_, m);
  return true;
}

void StatePredictor::reset_region_margins() {
  std::fill(region_margin_m_.begin(), region_margin_m_.end(), 0.0);
  max_region_margin_m_ = 0.0;
  std::fill(region_stop_time_margin_s_.begin(), region_stop_time_margin_s_.end(), 0.0);
  max_region_stop_time_margin_s_ = 0.0;
}

// --- construction -------------------------------------------------------

void StatePredictor::check_and_finish() {
  const StateGridSpec& g = spec_;
  if (g.v_nodes < 2 || g.theta_nodes < 2 || g.omega_nodes < 2) {
    throw std::invalid_argument("state grid needs >= 2 nodes on every axis");
  }
  if (g.check_refinement < 1)
    throw std::invalid_argument("state grid: check_refinement must be >= 1");
  if (g.refine_depth < 0 || g.refine_depth > kMaxRefineDepth) {
    throw std::invalid_argument("state grid: refine_depth must be in [0, " +
                                std::to_string(kMaxRefineDepth) + "], got " +
                                std::to_string(g.refine_depth));
  }
  if (!(g.variation_factor >= 0.0) || !(g.reach_extra_m >= 0.0) || !(g.stop_time_extra_s >= 0.0) ||
      !std::isfinite(g.variation_factor + g.reach_extra_m + g.stop_time_extra_s)) {
    throw std::invalid_argument(
        "state grid: variation_factor and the extras must be finite and >= 0");
  }
  if (g.region_v < 1 || g.region_v > 2 * (g.v_nodes - 1) || g.region_theta < 1 ||
      g.region_theta > g.theta_nodes - 1 || g.region_omega < 1 ||
      g.region_omega > g.omega_nodes - 1) {
    throw std::invalid_argument(
        "state grid: each region count must be in [1, cells along that axis]");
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
        std::snprintf(buf, sizeof buf, "state grid: %s[%zu] = %.9g must be finite and >= %.9g",
                      what, i, v[i], floor);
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
    throw std::invalid_argument(
        "state grid: reversal_mps and largest_swing_rad must be finite and >= 0");
  }
  // Refined cells: ascending, in range, with 27 sub-nodes and 8 sub-margins each.
  cell_refined_.assign(cells, -1);
  for (std::size_t b = 0; b < data_.refined_cells.size(); ++b) {
    const int c = data_.refined_cells[b];
    if (c < 0 || static_cast<std::size_t>(c) >= cells ||
        (b > 0 && c <= data_.refined_cells[b - 1])) {
      throw std::invalid_argument(
          "state grid: refined_cells must be ascending cell indices in [0, " +
          std::to_string(cells) + "), got " + std::to_string(c) + " at " + std::to_string(b));
    }
    cell_refined_[static_cast<std::size_t>(c)] = static_cast<int>(b);
  }
  if (data_.sub_reach_m.size() % 27 != 0 ||
      data_.sub_reach_m.size() / 27 < data_.refined_cells.size()) {
    throw std::invalid_argument(
        "state grid: sub_reach_m must hold 27 values per block, at least one "
        "block per refined cell, got " +
        std::to_string(data_.sub_reach_m.size()));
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
      throw std::invalid_argument("state grid: block " + std::to_string(b) +
                                  " is not reached from a refined cell");
    }
    for (int i = 0; i < 8; ++i) {
      const int child = data_.sub_children[8 * b + static_cast<std::size_t>(i)];
      if (child < 0) continue;
      if (static_cast<std::size_t>(child) <= b || static_cast<std::size_t>(child) >= blocks ||
          static_cast<std::size_t>(child) < data_.refined_cells.size() ||
          block_level_[static_cast<std::size_t>(child)] != 0 ||
          block_level_[b] >= kMaxRefineDepth) {
        throw std::invalid_argument("state grid: sub_children[" +
                                    std::to_string(8 * b + static_cast<std::size_t>(i)) +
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
  cell_reach_bound_m_.assign(cells, 0.0);
  cell_stop_bound_s_.assign(cells, 0.0);
  max_reach_m_ = 0.0;
  max_stop_s_ = 0.0;
  const int cv = v_cell_count(), ct = g.theta_nodes - 1, co = g.omega_nodes - 1;
  for (int iv = 0; iv < cv; ++iv) {
    for (int it = 0; it < ct; ++it) {
      for (int io = 0; io < co; ++io) {
        const std::size_t c = cell_index(iv, it, io);
        const int rv = iv * g.region_v / cv, rt = it * g.region_theta / ct,
                  ro = io * g.region_omega / co;
        cell_region_[c] = (rv * g.region_theta + rt) * g.region_omega + ro;
        double corner_reach = 0.0, corner_stop = 0.0;
        for (int d = 0; d < 8; ++d) {
          const std::size_t n =
              node_index(v_cell_node(iv) + (d >> 2), it + ((d >> 1) & 1), io + (d & 1));
          corner_reach = std::max(corner_reach, data_.reach_m[n]);
          corner_stop = std::max(corner_stop, data_.stop_time_s[n]);
        }
        if (cell_refined_[c] < 0) {
          max_reach_m_ = std::max(max_reach_m_, corner_reach + data_.reach_margin_m[c]);
          cell_reach_bound_m_[c] = std::max(0.0, corner_reach + data_.reach_margin_m[c]);
        }
        max_stop_s_ = std::max(max_stop_s_, corner_stop + data_.stop_time_margin_s[c]);
        cell_stop_bound_s_[c] = std::max(0.0, corner_stop + data_.stop_time_margin_s[c]);
      }
    }
  }
  for (std::size_t b = 0; b < blocks; ++b) {  // every block, a bound on its cells' predictions
    const auto first = data_.sub_reach_m.begin() + static_cast<std::ptrdiff_t>(27 * b);
    const auto margins = data_.sub_reach_margin_m.begin() + static_cast<std::ptrdiff_t>(8 * b);
    const double bound =
        *std::max_element(first, first + 27) + *std::max_element(margins, margins + 8);
    max_reach_m_ = std::max(max_reach_m_, bound);
    // A refined cell's predictions are its blocks' sub-cell values (each at
    // most its block's largest sub-node plus its largest sub-cell margin).
    double& cell_bound = cell_reach_bound_m_[static_cast<std::size_t>(block_cell_[b])];
    cell_bound = std::max(cell_bound, std::max(0.0, bound));
  }
  // The steepest rise of the node values towards each speed face of the
  // box (negative half: node 0 against node 1; positive half: the last node
  // against the one before), for set_speed_tolerance()'s extrapolation.
  {
    const int h = g.v_nodes;
    const double dv_mps = envelope_.v_mps / (h - 1);
    const int edge[2][2] = {{0, 1}, {2 * h - 1, 2 * h - 2}};
    for (std::size_t k = 0; k < 2; ++k) {
      edge_reach_slope_[k] = 0.0;
      edge_stop_slope_[k] = 0.0;
      for (int it = 0; it < g.theta_nodes; ++it) {
        for (int io = 0; io < g.omega_nodes; ++io) {
          const std::size_t a = node_index(edge[k][0], it, io), b = node_index(edge[k][1], it, io);
          edge_reach_slope_[k] =
              std::max(edge_reach_slope_[k], (data_.reach_m[a] - data_.reach_m[b]) / dv_mps);
          edge_stop_slope_[k] =
              std::max(edge_stop_slope_[k], (data_.stop_time_s[a] - data_.stop_time_s[b]) / dv_mps);
        }
      }
    }
  }
  region_margin_m_.assign(static_cast<std::size_t>(region_count()), 0.0);
  max_region_margin_m_ = 0.0;
  region_stop_time_margin_s_.assign(static_cast<std::size_t>(region_count()), 0.0);
  max_region_stop_time_margin_s_ = 0.0;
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

}  // namespace craned::safety
