// The plant linearised about rest (eqs. 5-6, with the errata of
// paper-notes.md), its exact zero-order-hold discretisation, and the condensed
// prediction matrices of eq. (11) used by every MPC. Built once at configure
// time; only zoh_step() runs in the real-time cycle.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

using Matrix4 = Eigen::Matrix<double, 4, 4>;
using Vector4 = Eigen::Matrix<double, 4, 1>;

struct LinearModel {
  Matrix4 A;  ///< state matrix (continuous: d/dt s = A s + B F; discrete: s+ = A s + B F)
  Vector4 B;  ///< input matrix, per newton
};

/// Continuous-time linearisation about [x, 0, 0, 0].
LinearModel linearise(const CraneParams& p);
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

}  // namespace craned
