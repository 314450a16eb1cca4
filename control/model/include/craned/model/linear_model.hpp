// The plant linearised about rest (eqs. 5-6, with the errata of
// paper-notes.md), its exact zero-order-hold discretisation, and the condensed
// prediction matrices of eq. (11) used by every MPC. Built once at configure
// time; linearise() and zoh_step() may also run in the real-time cycle
// (fixed-size, allocation-free), e.g. for a rope length that changes.
//
// The input depends on the drive (CraneParams::drive):
//   force mode:    u = F (N);   x'' = (m g theta + F) / M,
//                               theta'' = -((M+m) g / (l M)) theta - F / (l M);
//   velocity mode: u = the speed setpoint (m/s) of the drive's speed loop,
//                  the trolley acceleration a = (u - v) / tau (first-order lag),
//                               x'' = a,  theta'' = -(g / l) theta - a / l.
// In velocity mode the swing does not depend on the masses at all.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

using Matrix4 = Eigen::Matrix<double, 4, 4>;
using Vector4 = Eigen::Matrix<double, 4, 1>;

struct LinearModel {
  Matrix4 A;  ///< state matrix (continuous: d/dt s = A s + B u; discrete: s+ = A s + B u)
  Vector4 B;  ///< input matrix: per newton (force mode) or per m/s of setpoint (velocity mode)
};

/// Continuous-time linearisation about [x, 0, 0, 0], in the crane's drive mode.
LinearModel linearise(const CraneParams& p);
/// The same for rope length `rope_length_m` instead of p.rope_length_m.
/// RT: fixed-size, allocation-free (a model that follows the rope length).
LinearModel linearise(const CraneParams& p, double rope_length_m);
/// Exact zero-order-hold discretisation over `period_s` (matrix exponential).
LinearModel discretise_zoh(const LinearModel& continuous, double period_s);
/// linearise + discretise_zoh over p.period_s.
LinearModel discrete_model(const CraneParams& p);
/// RT: the same zero-order-hold step over any `dt_s` in [0, 1] s, without
/// allocation (fixed-size Taylor series with scaling and squaring; agrees
/// with discretise_zoh to about 1e-13). Used in the cycle to carry a
/// measured state over a delay. Outside [0, 1] s: NaN matrices.
LinearModel zoh_step(const LinearModel& continuous, double dt_s);

/// Y = P s0 + Psi U, with Y = [s(1); ...; s(Np)] (4 Np rows) and U the free
/// moves. Move j is held for block_lengths[j] consecutive periods.
struct Prediction {
  Eigen::MatrixXd P;    ///< 4 Np x 4
  Eigen::MatrixXd Psi;  ///< 4 Np x number of moves
  std::vector<int> block_lengths;
  int horizon() const { return static_cast<int>(P.rows() / kStateSize); }
  int moves() const { return static_cast<int>(Psi.cols()); }
  /// Row of Y holding state component `component` at step k (1..Np).
  static int row(int k, int component) { return (k - 1) * kStateSize + component; }
};

/// Eq. (11): Np prediction steps, Nc free moves, moves after Nc held at the
/// last one. Requires 1 <= Nc <= Np.
Prediction predict(const LinearModel& discrete, int Np, int Nc);
/// Input blocking: move j held for block_lengths[j] periods; Np = their sum.
Prediction predict_blocked(const LinearModel& discrete, const std::vector<int>& block_lengths);

/// A blocking of `horizon` periods into at most `moves` moves: the first
/// `fine` last one period each, the rest grow linearly in length (the end of
/// coarse block i at rest * i (i + 1) / (K (K + 1))). Used by the MPCs whose
/// horizon follows the crane.
std::vector<int> growing_blocks(int horizon, int fine, int moves);

/// The discrete model the MPCs plan with, and its input.
///   force mode:    discrete_model(p); the input is the force F, |F| <= F_max.
///   velocity mode: the input is w = u - v, the speed setpoint's lead over
///                  the trolley speed at the start of each period (the drive
///                  gets u = v + w): s+ = (A + B e_v') s + B w. The speed
///                  loop's lag starts each period's acceleration at w / tau
///                  and lets it decay, so |w| <= tau accel_limit bounds the
///                  acceleration of every period, and w = 0 holds the speed
///                  (as F = 0 lets the trolley coast).
LinearModel planning_model(const CraneParams& p);
/// |input| bound of planning_model: F_max, or tau accel_limit (m/s).
double planning_input_limit(const CraneParams& p);
/// The drive's command for planning input `input` at state `s` (any frame:
/// mirrored states give mirrored commands). RT.
inline double drive_command(const CraneParams& p, const State& s, double input) {
  return p.velocity_mode() ? s[kV] + input : input;
}
/// The force (M + m) a that planning input `input` stands for: the force
/// itself, or (M + m) w / tau. For input weights in N^2.
double planning_input_force_scale(const CraneParams& p);

}  // namespace craned
