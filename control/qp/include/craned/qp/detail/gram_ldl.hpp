// Implementation detail of QpSolver (not for direct use): the LDL'
// factorisation of the Gram matrix G_WW = M_W M_W' of the active constraint
// rows, kept up to date as rows are appended and removed, so that an active
// set change costs O(size^2) instead of a refactorisation (DAQP,
// Arnstrom/Bemporad/Axehill 2022). Sized once; no member allocates.
//
// Threads: owned by one QpSolver; called from its solve() (real-time).
#pragma once

#include <Eigen/Core>

namespace craned::qp::detail {

class GramLdl {
 public:
  /// Reserves room for up to `capacity` rows.
  explicit GramLdl(int capacity);

  int size() const { return size_; }
  int capacity() const { return static_cast<int>(d_.size()); }
  void clear() { size_ = 0; }

  /// Stages a candidate row j: `cross` holds G(W_i, j) for the size() active
  /// rows, `diag` is G(j, j). Returns the Schur complement
  /// G(j, j) - G(j, W) G_WW^{-1} G(W, j); near zero means row j is linearly
  /// dependent on the active rows.
  double stage(const Eigen::Ref<const Eigen::VectorXd>& cross, double diag);
  /// Appends the staged row (Schur complement > 0 and size() < capacity()).
  void append_staged();
  /// coefficients.head(size()) = G_WW^{-1} G(W, j) for the staged row j:
  /// the combination of active rows that reproduces row j when it is dependent.
  void staged_coefficients(Eigen::Ref<Eigen::VectorXd> coefficients) const;
  /// Removes the row at `position` (0 = first appended) and refactors the
  /// rows after it by a rank-one update.
  void remove(int position);
  /// b.head(size()) := G_WW^{-1} b.head(size()).
  void solve_in_place(Eigen::Ref<Eigen::VectorXd> b) const;

 private:
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  void forward_substitute(Eigen::Ref<Eigen::VectorXd> b) const;   // b := L^{-1} b
  void backward_substitute(Eigen::Ref<Eigen::VectorXd> b) const;  // b := L'^{-1} b

  int size_ = 0;
  RowMajorMatrix l_;         ///< unit lower triangular factor (strict lower part used)
  Eigen::VectorXd d_;        ///< diagonal factor, all > 0
  Eigen::VectorXd staged_;   ///< L^{-1} G(W, j) of the staged row
  double staged_schur_ = 0;  ///< its Schur complement
  Eigen::VectorXd work_;     ///< scratch for remove()
};

}  // namespace craned::qp::detail
