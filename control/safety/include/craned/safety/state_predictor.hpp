// The state-aware braking predictor (beyond the paper): a braking reach that
// is never short anywhere in the operating envelope, as a function of the
// whole swing state (v, theta, theta_dot), for any braking controller.
//
// Construction (docs/safe-distance.md, "The never-short predictor"):
//   * The envelope is a box in the trolley speed v, the swing angle theta and
//     the scaled swing rate omega = sqrt(l/g) theta_dot (omega has the unit
//     of an angle: sqrt(theta^2 + omega^2) is the free swing amplitude):
//     |v| <= v_mps, |theta| <= theta_rad, |omega| <= omega_rad.
//   * The speed axis is split at v = 0 into two halves, each with its own
//     node plane at v = 0, learned from v = -/+kZeroSpeedBandMps: the braking
//     controllers pick the braking direction from the sign of v (BrakingMpc
//     from the momentum when |v| <= 1e-6 m/s), so the reach jumps at v = 0
//     and no cell may straddle it. Inside the band |v| <= kZeroSpeedBandMps
//     the larger of both sides is predicted.
//   * Offline, the braking controller is run on the NONLINEAR plant from
//     every point of a check lattice that refines a node grid over the box
//     by `check_refinement` sub-intervals per cell edge. The node values
//     (reach, stop time) define a trilinear interpolant I.
//   * Per cell c, with e = actual - I at the lattice points of the closed
//     cell (e = 0 at its corners):
//         margin_c = max e + variation_factor * sum_axes max |delta_axis e|
//                    + sum_axes max |delta2_axis e| + extra
//     where delta_axis e is the difference of e between neighbouring lattice
//     points along that axis inside the cell and delta2_axis e the second
//     difference of three in a row (it bounds the peak of a kink between
//     lattice points, which the first differences miss when its two
//     slopes are equal and opposite). Any state of the cell lies
//     within half a lattice step of a lattice point in each axis, so if e
//     varies between lattice neighbours by no more than the largest such
//     difference seen in the cell (the lattice resolves e), the sup of e over
//     the cell is at most max e + 1/2 sum max |delta e|; variation_factor = 1
//     doubles that allowance. Where the reach jumps or kinks inside a cell,
//     the jump shows in delta e and the cell's margin grows by it.
//   * Rough cells are refined: a cell whose reach margin exceeds
//     max(refine_above_m, refine_fraction x its largest corner reach) is split
//     into 2 x 2 x 2 sub-cells whose 27 nodes are its check-lattice points
//     (check_refinement 2); each sub-cell gets a check lattice of its own
//     (the cell's lattice refined twice more) and its margin by the same
//     rule, and a sub-cell that still exceeds it is split again, down to
//     refine_depth levels.
//     Where the closed loop bifurcates (the braking plan changes character
//     when the swing limit binds, e.g. v = 0.28 m/s, theta = -0.015 rad,
//     omega = 0.022 rad: 4 cm of reach within 1 mrad of omega), one level cuts
//     the over-prediction of the cell by about 4. The stop time is not refined.
//   * Online: predict() = I(state) + margin_c + region margin (below),
//     O(1) and allocation-free: three axis look-ups, 8 node reads per
//     quantity (8 more per refinement level for the reach), one margin read.
// The claim "never short" is then tested independently on random held-out
// states and by an adversarial search (crane-learn --evaluate, tests/safety).
//
// Outside the envelope (|v|, |theta| or |omega| beyond the box, |v| beyond
// it by more than the speed tolerance (set_speed_tolerance()), or a
// non-finite input) predict() says so: in_envelope = false and `outside`
// names the cause. The value it returns there is NOT a bound: it is the
// prediction at the nearest state of the box (non-finite input: the largest
// prediction of the whole envelope). The caller must treat in_envelope ==
// false as a fault input.
//
// Regions (for the stop-performance monitor): the cells are grouped into a
// coarse grid of regions (spec.region_v x region_theta x region_omega). Each
// region carries an additive reach margin, 0 as learned, that a monitor may
// widen (never narrow) when a real stop needed more than predicted, and an
// additive stop-time margin it widens when a real stop took longer than
// predicted (the zone multiplies the stop time by the closing speed of an
// approaching obstacle); an operator may reset both to the learned model.
// predict() adds them and reports the region. Persisting the widened margins is the caller's
// business (key them to LearnedModel::content_sha256, so that a relearned model starts clean).
//
// Threads: from_parts() at start-up (learning is offline, craned_safety_offline:
// learn_state_predictor(), craned/safety/offline/model_fitting.hpp); predict(),
// interpolate(), region_of(), widen_region() and reset_region_margins() are
// allocation-free and run inside the real-time cycle (one thread owns the
// region margins: widen them from the thread that calls predict()).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "craned/model/state.hpp"

namespace craned::safety {

/// The operating envelope: a box in (v, theta, omega = sqrt(l/g) theta_dot).
struct StateEnvelope {
  double v_mps = 0.0;      ///< |v| <= v_mps
  double theta_rad = 0.0;  ///< |theta| <= theta_rad
  double omega_rad = 0.0;  ///< |sqrt(l/g) theta_dot| <= omega_rad
};

struct StateGridSpec {
  int v_nodes = 25;      ///< per direction of travel, over [0, v_mps] (2 v_nodes in all)
  int theta_nodes = 9;   ///< over [-theta_rad, theta_rad]
  int omega_nodes = 13;  ///< over [-omega_rad, omega_rad]
  /// Check lattice: each cell edge split into this many sub-intervals.
  int check_refinement = 2;
  /// Weight of the variation allowance in the cell margin (1: twice the
  /// half-step bound, see the header comment).
  double variation_factor = 1.0;
  double reach_extra_m = 0.0005;    ///< added to every cell's reach margin
  double stop_time_extra_s = 0.05;  ///< added to every cell's stop-time margin (one period)
  /// Refine a cell whose reach margin exceeds max(refine_above_m,
  /// refine_fraction x its largest corner reach); refine_above_m <= 0: never.
  double refine_above_m = 0.003;
  double refine_fraction = 0.015;
  int refine_depth = 2;  ///< levels of refinement (0: none; at most kMaxRefineDepth)
  /// Regions of the stop-performance monitor: bands of cells per axis
  /// (region_v bands over the 2 (v_nodes - 1) speed cells; even keeps the
  /// two directions of travel apart).
  int region_v = 8;
  int region_theta = 2;
  int region_omega = 2;
};

/// Why a state is outside the envelope (bit mask; 0 inside).
enum EnvelopeExit : std::uint8_t {
  kInsideEnvelope = 0,
  kSpeedOutside = 1,       ///< |v| > v_mps
  kSwingAngleOutside = 2,  ///< |theta| > theta_rad
  kSwingRateOutside = 4,   ///< |sqrt(l/g) theta_dot| > omega_rad
  kNotFinite = 8,          ///< NaN or infinite input
};

struct StatePrediction {
  double reach_m = 0.0;      ///< payload reach if braking starts now (never short inside)
  double stop_time_s = 0.0;  ///< time to rest (never short inside)
  bool in_envelope = true;
  std::uint8_t outside = kInsideEnvelope;  ///< EnvelopeExit bits
  int cell = -1;                           ///< flat cell index (-1: non-finite input)
  int region = -1;                         ///< region index (-1: non-finite input)
  double region_margin_m = 0.0;            ///< the region's widened margin included in reach_m
  double region_stop_time_margin_s = 0.0;  ///< the region's widened margin in stop_time_s
};

/// One value per node and per cell of a learned grid.
struct StateGridData {
  std::vector<double> reach_m;        ///< per node, index (iv * nt + it) * no + io, iv < 2 v_nodes
  std::vector<double> stop_time_s;    ///< per node
  std::vector<double> max_swing_rad;  ///< per node: largest |theta| while braking
  std::vector<double>
      reach_margin_m;  ///< per cell, index (iv * (nt-1) + it) * (no-1) + io, iv < 2 (v_nodes-1)
  std::vector<double> stop_time_margin_s;  ///< per cell
  /// Refinement blocks. refined_cells (ascending) are the coarse cells split
  /// once; block b < refined_cells.size() is refined_cells[b]'s. Every block
  /// has 3 x 3 x 3 sub-node reaches (index (a * 3 + b) * 3 + c along v,
  /// theta, omega), 2 x 2 x 2 sub-cell reach margins (index (a * 2 + b) * 2
  /// + c) and, per sub-cell, the block that splits it again (-1: none;
  /// always a later block, each block below the first level named once).
  std::vector<int> refined_cells;
  std::vector<double> sub_reach_m;
  std::vector<double> sub_reach_margin_m;
  std::vector<int> sub_children;
  /// Largest |theta| of any run of the learning (the physics check's swing
  /// bound for the sub-nodes, whose own runs' swing is not kept).
  double largest_swing_rad = 0.0;
  /// Largest speed against the initial direction of travel seen in any run
  /// from v > 1e-6 m/s (the physics check at load allows that much reversing).
  double reversal_mps = 0.0;
};

/// Geometry of one region (for listing a monitor's history).
struct RegionBounds {
  double v_lo_mps, v_hi_mps, theta_lo_rad, theta_hi_rad, omega_lo_rad, omega_hi_rad;
};

class StatePredictor {
 public:
  StatePredictor() = default;

  /// From stored values (a loaded file, or what learn_state_predictor()
  /// computed); throws std::invalid_argument naming the first
  /// inconsistency (sizes, non-finite or negative values, margins below the
  /// spec's extras).
  static StatePredictor from_parts(double rope_length_m, double gravity_mps2,
                                   const StateEnvelope& envelope, const StateGridSpec& spec,
                                   StateGridData data);

  /// The conservative prediction (see the header comment). Allocation-free.
  StatePrediction predict(double v_mps, double theta_rad, double theta_dot_radps) const;
  /// The interpolated node values without any margin (clamped to the box).
  StatePrediction interpolate(double v_mps, double theta_rad, double theta_dot_radps) const;
  /// The coarse trilinear interpolant of the nodes inside cell `cell` at the
  /// fractions f (each in [0, 1], along v, theta, omega), no margin, no
  /// refinement (the learning's residuals; each side of v = 0 separately).
  double reach_in_cell(std::size_t cell, const std::array<double, 3>& f) const;
  double stop_time_in_cell(std::size_t cell, const std::array<double, 3>& f) const;
  /// EnvelopeExit bits of a state (0: inside).
  std::uint8_t envelope_exit(double v_mps, double theta_rad, double theta_dot_radps) const;
  /// A speed within `tolerance_mps` beyond the box (|v| <= v_mps +
  /// tolerance) is inside: the speed estimate's noise at cruise and the
  /// normal controller's soft speed limit cross the box's 1 mm/s headroom
  /// by a fraction of a mm/s, which must not be a fault. predict() there is
  /// the edge cell's value plus 2 s_max (|v| - v_mps), s_max the steepest
  /// rise of the reach (of the stop time) from the last speed node layer to
  /// the edge one: a linear extrapolation over at most a quarter of a node
  /// spacing, with twice the edge's slope for its curvature
  /// (tests/safety/state_predictor_test.cpp checks it on the nonlinear
  /// plant for the shipped models). Throws std::invalid_argument naming the
  /// value outside [0, dv / 4]. Start-up only (0: the box, as learned).
  void set_speed_tolerance(double tolerance_mps);
  double speed_tolerance_mps() const { return speed_tolerance_mps_; }

  // --- regions (stop-performance monitor) ---
  int region_count() const { return spec_.region_v * spec_.region_theta * spec_.region_omega; }
  /// Region of a state (clamped to the box); -1 for a non-finite input.
  int region_of(double v_mps, double theta_rad, double theta_dot_radps) const;
  RegionBounds region_bounds(int region) const;
  double region_margin_m(int region) const;
  /// Raises the region's margin to `margin_m` if that is larger (never
  /// lowers it). False for a bad region or a negative / non-finite margin.
  bool widen_region(int region, double margin_m);
  /// The same for the region's stop-time margin (added to stop_time_s: a
  /// real stop that took longer than predicted widens it).
  double region_stop_time_margin_s(int region) const;
  bool widen_region_stop_time(int region, double margin_s);
  /// Back to the learned model (every region margin 0, reach and stop time).
  void reset_region_margins();

  const StateEnvelope& envelope() const { return envelope_; }
  const StateGridSpec& spec() const { return spec_; }
  const StateGridData& data() const { return data_; }
  double rope_length_m() const { return rope_length_m_; }
  double gravity_mps2() const { return gravity_mps2_; }
  int node_count() const;
  int cell_count() const;
  /// RT, allocation-free. An upper bound of predict() over every state of
  /// the box lo <= (v, theta, theta_dot) <= hi (theta_dot in rad/s, not
  /// omega): the largest cell bound (a multilinear interpolant peaks at a
  /// corner: the cell's largest node plus its margin; a refined cell's
  /// blocks' largest sub-node plus largest sub-margin) plus its region's
  /// margin, over the cells the box meets. in_envelope: the box lies inside
  /// the envelope (the part outside is bounded by the edge cells, no bound
  /// for the states there). Non-finite or empty bounds: the envelope's
  /// largest prediction, not in the envelope.
  StatePrediction bound_over_box(const std::array<double, 3>& lo,
                                 const std::array<double, 3>& hi) const;
  /// Largest predict() over the whole envelope (without region margins).
  double envelope_max_reach_m() const { return max_reach_m_; }
  double envelope_max_stop_time_s() const { return max_stop_s_; }

  /// Speed of node iv in [0, 2 v_nodes): the negative half first (its last
  /// node is -0), then the positive half (its first node is +0).
  double node_v(int iv) const;
  double node_theta(int it) const;
  double node_omega(int io) const;
  /// The state of a node (x = 0; v = -/+kZeroSpeedBandMps for the two nodes at 0).
  State node_state(int iv, int it, int io) const;
  int v_node_count() const { return 2 * spec_.v_nodes; }
  int v_cell_count() const { return 2 * (spec_.v_nodes - 1); }
  /// Lower speed node of speed cell ic (the upper one is that + 1).
  int v_cell_node(int ic) const { return ic < spec_.v_nodes - 1 ? ic : ic + 1; }
  std::size_t node_index(int iv, int it, int io) const;
  /// The state of sub-node (a, b, c) in {0, 1, 2}^3 of refinement block
  /// `block` (any level); x = 0.
  State sub_node_state(int block, int a, int b, int c) const;
  /// Refinement level of a block (1: splits a coarse cell).
  int block_level(int block) const { return block_level_[static_cast<std::size_t>(block)]; }
  std::size_t cell_index(int iv, int it, int io) const;

 private:
  struct Locate {
    int node[3];  ///< lower corner node per axis
    int cell[3];  ///< cell per axis
    double f[3];
    std::uint8_t outside;
  };
  /// v_side: -1 the negative half, +1 the positive one, 0 by the sign of v.
  Locate locate(double v_mps, double theta_rad, double theta_dot_radps, int v_side = 0) const;
  /// Cell `cell` (flat index) at fractions `f` inside it.
  Locate locate_in_cell(std::size_t cell, const std::array<double, 3>& f) const;
  StatePrediction predict_side(double v_mps, double theta_rad, double theta_dot_radps, int v_side,
                               bool margins) const;
  double blend(const std::vector<double>& nodes, const Locate& at) const;
  /// The reach of refined cell block b at fractions f (sub-node interpolation,
  /// plus the sub-cell's margin when `margin`).
  double refined_reach(int b, const double f[3], bool margin) const;
  void check_and_finish();

  double rope_length_m_ = 0.0;
  double gravity_mps2_ = 0.0;
  double sqrt_l_over_g_ = 0.0;
  StateEnvelope envelope_;
  StateGridSpec spec_;
  StateGridData data_;
  std::vector<int> cell_region_;  ///< region of each cell
  std::vector<double>
      cell_reach_bound_m_;  ///< per cell: the most predict() gives in it (no region margin)
  std::vector<double> cell_stop_bound_s_;  ///< per cell: the same for the stop time
  std::vector<int> cell_refined_;          ///< per cell: index into refined_cells, -1 if coarse
  std::vector<int> block_level_;           ///< per block: 1 for a root
  std::vector<int> block_cell_;            ///< per block: the coarse cell it lies in
  std::vector<std::array<double, 3>>
      block_origin_;                     ///< per block: lower corner, fractions of the cell
  std::vector<double> block_size_;       ///< per block: edge, fraction of the cell
  std::vector<double> region_margin_m_;  ///< widened by a monitor, 0 as learned
  double max_region_margin_m_ = 0.0;
  std::vector<double> region_stop_time_margin_s_;  ///< widened by a monitor, 0 as learned
  double max_region_stop_time_margin_s_ = 0.0;
  double max_reach_m_ = 0.0;
  double max_stop_s_ = 0.0;
  double speed_tolerance_mps_ = 0.0;          ///< set_speed_tolerance()
  std::array<double, 2> edge_reach_slope_{};  ///< m per m/s: negative, positive face
  std::array<double, 2> edge_stop_slope_{};   ///< s per m/s
};

/// Deepest refinement predict() descends (bounds its cost).
inline constexpr int kMaxRefineDepth = 3;

/// Half-width of the speed band about 0 in which both directions of braking
/// are predicted (the larger); the two node planes at 0 are learned at its
/// edges. Above BrakingMpc's 1e-6 m/s, below any speed that matters.
inline constexpr double kZeroSpeedBandMps = 1e-5;

}  // namespace craned::safety
