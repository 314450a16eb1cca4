#include "craned/qp/detail/gram_ldl.hpp"

namespace craned::qp::detail {

GramLdl::GramLdl(int capacity)
    : l_(RowMajorMatrix::Zero(capacity, capacity)),
      d_(Eigen::VectorXd::Zero(capacity)),
      staged_(Eigen::VectorXd::Zero(capacity)),
      work_(Eigen::VectorXd::Zero(capacity)) {}

void GramLdl::forward_substitute(Eigen::Ref<Eigen::VectorXd> b) const {
  for (int i = 1; i < size_; ++i) {
    b(i) -= l_.row(i).head(i).dot(b.head(i));
  }
}

void GramLdl::backward_substitute(Eigen::Ref<Eigen::VectorXd> b) const {
  // L' is upper triangular; column i of L' is row i of L.
  for (int i = size_ - 1; i > 0; --i) {
    b.head(i) -= b(i) * l_.row(i).head(i).transpose();
  }
}

double GramLdl::stage(const Eigen::Ref<const Eigen::VectorXd>& cross, double diag) {
  // [G_WW g; g' diag] = [L 0; r' 1] diag(D, s) [L' r; 0 1] with
  // L D r = g and s = diag - r' D r; staged_ = D r = L^{-1} g.
  staged_.head(size_) = cross.head(size_);
  forward_substitute(staged_);
  double schur = diag;
  for (int i = 0; i < size_; ++i) schur -= staged_(i) * staged_(i) / d_(i);
  staged_schur_ = schur;
  return schur;
}

void GramLdl::append_staged() {
  for (int k = 0; k < size_; ++k) l_(size_, k) = staged_(k) / d_(k);
  d_(size_) = staged_schur_;
  ++size_;
}

void GramLdl::staged_coefficients(Eigen::Ref<Eigen::VectorXd> coefficients) const {
  coefficients.head(size_) = staged_.head(size_).cwiseQuotient(d_.head(size_));
  backward_substitute(coefficients);
}

void GramLdl::remove(int position) {
  // Deleting row/column r of L D L' leaves the leading block as it is and
  // turns the trailing block into L33 D33 L33' + d_r l l' (l: column r of L
  // below the diagonal), refactored by the rank-one update of Gill, Golub,
  // Murray and Saunders (1974, method C1).
  const int r = position;
  const int first = r + 1;
  const int len = size_ - first;
  for (int i = 0; i < len; ++i) work_(i) = l_(first + i, r);
  double alpha = d_(r);
  for (int j = 0; j < len; ++j) {
    const int jj = first + j;
    const double p = work_(j);
    const double d_old = d_(jj);
    const double d_new = d_old + alpha * p * p;
    const double beta = p * alpha / d_new;
    alpha *= d_old / d_new;
    d_(jj) = d_new;
    for (int i = j + 1; i < len; ++i) {
      const int ii = first + i;
      work_(i) -= p * l_(ii, jj);
      l_(ii, jj) += beta * work_(i);
    }
  }
  // Close the gap: rows after r move up one, column r drops out.
  for (int ii = first; ii < size_; ++ii) {
    for (int k = 0; k < r; ++k) l_(ii - 1, k) = l_(ii, k);
    for (int k = first; k < ii; ++k) l_(ii - 1, k - 1) = l_(ii, k);
    d_(ii - 1) = d_(ii);
  }
  --size_;
}

void GramLdl::solve_in_place(Eigen::Ref<Eigen::VectorXd> b) const {
  forward_substitute(b);
  b.head(size_).array() /= d_.head(size_).array();
  backward_substitute(b);
}

}  // namespace craned::qp::detail
