// Dual active-set QP solver (Goldfarb-Idnani family, organised as DAQP:
// Arnstrom, Bemporad, Axehill 2022).
//
// With x_free = -H^{-1} g the unconstrained minimiser and C = [I; A], the
// problem is a least-distance problem in the metric of H. For an active set W
// (each member held at one of its limits b_i) the equality-constrained
// minimiser is
//     x = x_free - H^{-1} C_W' lambda,   G_WW lambda = C_W x_free - b_W,
// with G = C H^{-1} C' precomputed at setup(). The multipliers lambda are the
// ones of the stationarity condition H x + g + C' lambda = 0, so lambda >= 0
// at an upper limit and <= 0 at a lower limit (dual feasibility).
//
// The iteration keeps lambda dual feasible and raises the dual objective:
//  - if the target multipliers of W are dual feasible, take them; if every
//    other constraint is then satisfied, x is optimal, else add the most
//    violated constraint;
//  - otherwise step from lambda towards the target until a multiplier reaches
//    zero, and drop that constraint;
//  - a constraint that depends linearly on W is added by moving along the
//    null-space direction of the enlarged set until a member can be dropped;
//    if none can, the dual is unbounded: the problem is infeasible.
// W's Gram block is kept as an LDL' factorisation updated on every change.
#include "craned/qp/qp_solver.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>

namespace craned::qp {
namespace {

constexpr int kLower = -1;
constexpr int kEquality = 0;
constexpr int kUpper = 1;

/// A candidate row whose Schur complement is below this fraction of its own
/// Gram diagonal counts as linearly dependent on the active rows.
constexpr double kDependentRow = 1e-10;
/// H is rejected when its smallest Cholesky pivot squared is below this
/// fraction of its largest diagonal entry (numerically singular).
constexpr double kSingularHessian = 1e-14;
/// The solution is refined when an active row misses its limit by more than
/// this fraction of the primal tolerance.
constexpr double kRefineAbove = 0.1;
/// Relative asymmetry of H accepted.
constexpr double kAsymmetry = 1e-12;

bool valid_limits(const Eigen::Ref<const Eigen::VectorXd>& lower,
                  const Eigen::Ref<const Eigen::VectorXd>& upper) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    // !(lo <= up) also rejects NaN.
    if (!(lower(i) <= upper(i)) || lower(i) == inf || upper(i) == -inf) return false;
  }
  return true;
}

bool symmetric(const Eigen::Ref<const Eigen::MatrixXd>& H) {
  const double scale = std::max(1.0, H.cwiseAbs().maxCoeff());
  for (Eigen::Index j = 0; j < H.cols(); ++j) {
    for (Eigen::Index i = 0; i < j; ++i) {
      if (std::abs(H(i, j) - H(j, i)) > kAsymmetry * scale) return false;
    }
  }
  return true;
}

}  // namespace

const char* to_string(QpStatus s) {
  switch (s) {
    case QpStatus::kSolved:
      return "solved";
    case QpStatus::kInfeasible:
      return "infeasible";
    case QpStatus::kMaxIterations:
      return "max_iterations";
    case QpStatus::kNotConvex:
      return "not_convex";
    case QpStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

QpSolver::QpSolver(int num_variables, int num_constraints, QpSettings settings)
    : n_(num_variables < 0 ? 0 : num_variables),
      m_(num_constraints < 0 ? 0 : num_constraints),
      settings_(settings),
      x_(Eigen::VectorXd::Zero(n_)),
      w_(Eigen::VectorXd::Zero(n_)),
      z_(Eigen::VectorXd::Zero(m_)),
      c_(RowMajorMatrix::Zero(total(), n_)),
      h_(Eigen::MatrixXd::Zero(n_, n_)),
      factor_(Eigen::MatrixXd::Zero(n_, n_)),
      h_inv_c_(Eigen::MatrixXd::Zero(n_, total())),
      gram_(Eigen::MatrixXd::Zero(total(), total())),
      inverse_norm_(Eigen::VectorXd::Zero(total())),
      lower_(Eigen::VectorXd::Zero(total())),
      upper_(Eigen::VectorXd::Zero(total())),
      x_free_(Eigen::VectorXd::Zero(n_)),
      free_value_(Eigen::VectorXd::Zero(total())),
      value_(Eigen::VectorXd::Zero(total())),
      ldl_(n_),
      active_(Eigen::VectorXi::Zero(n_)),
      active_side_(Eigen::VectorXi::Zero(n_)),
      active_mask_(Eigen::VectorXd::Zero(total())),
      active_gram_(Eigen::MatrixXd::Zero(total(), n_)),
      score_(Eigen::VectorXd::Zero(total())),
      lambda_(Eigen::VectorXd::Zero(n_)),
      lambda_target_(Eigen::VectorXd::Zero(n_)),
      cross_(Eigen::VectorXd::Zero(n_)),
      coefficients_(Eigen::VectorXd::Zero(n_)),
      residual_(Eigen::VectorXd::Zero(n_)),
      correction_(Eigen::VectorXd::Zero(n_)) {}

QpStatus QpSolver::setup(const Eigen::Ref<const Eigen::MatrixXd>& H,
                         const Eigen::Ref<const Eigen::MatrixXd>& A) {
  ready_ = false;
  clear_warm_start();
  if (n_ == 0 || H.rows() != n_ || H.cols() != n_ || A.rows() != m_ || (m_ > 0 && A.cols() != n_)) {
    return finish(QpStatus::kInvalidInput);
  }
  if (!H.allFinite() || !A.allFinite()) return finish(QpStatus::kInvalidInput);
  if (!symmetric(H)) return finish(QpStatus::kNotConvex);

  h_ = H;
  factor_ = H;
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(factor_);  // in place: no allocation
  if (llt.info() != Eigen::Success) return finish(QpStatus::kNotConvex);
  const double smallest_pivot = factor_.diagonal().minCoeff();
  if (smallest_pivot * smallest_pivot <= kSingularHessian * H.diagonal().maxCoeff()) {
    return finish(QpStatus::kNotConvex);
  }

  // With H = L L': M' = L^{-1} C' (the rows of M = C L^{-T} are the
  // constraints in the coordinates where the cost is a plain distance),
  // G = M M' (better conditioned than forming C H^{-1} C' directly), and
  // H^{-1} C' = L^{-T} M'.
  c_.topRows(n_).setIdentity();
  c_.bottomRows(m_) = A;
  h_inv_c_ = c_.transpose();
  llt.matrixL().solveInPlace(h_inv_c_);
  gram_.noalias() = h_inv_c_.transpose() * h_inv_c_;
  // Exactly symmetric: the iteration reads G by rows and by columns.
  gram_.triangularView<Eigen::StrictlyLower>() = gram_.transpose();
  llt.matrixU().solveInPlace(h_inv_c_);
  for (int i = 0; i < total(); ++i) {
    inverse_norm_(i) = gram_(i, i) > 0.0 ? 1.0 / std::sqrt(gram_(i, i)) : 1.0;
  }
  ready_ = true;
  status_ = QpStatus::kSolved;
  return status_;
}

QpStatus QpSolver::solve(const Eigen::Ref<const Eigen::VectorXd>& g,
                         const Eigen::Ref<const Eigen::VectorXd>& x_lower,
                         const Eigen::Ref<const Eigen::VectorXd>& x_upper,
                         const Eigen::Ref<const Eigen::VectorXd>& a_lower,
                         const Eigen::Ref<const Eigen::VectorXd>& a_upper) {
  iterations_ = 0;
  if (!ready_ || !valid_solve_input(g, x_lower, x_upper, a_lower, a_upper)) {
    return finish(QpStatus::kInvalidInput);
  }
  load_problem(g, x_lower, x_upper, a_lower, a_upper);
  if (settings_.warm_start) {
    prepare_warm_start();
  } else {
    clear_warm_start();
  }
  const QpStatus status = iterate();
  compute_x();
  if (status == QpStatus::kSolved) refine(g);
  write_multipliers();
  // A failed solve leaves no trustworthy start for the next one.
  if (status != QpStatus::kSolved) clear_warm_start();
  return finish(status);
}

bool QpSolver::valid_solve_input(const Eigen::Ref<const Eigen::VectorXd>& g,
                                 const Eigen::Ref<const Eigen::VectorXd>& x_lower,
                                 const Eigen::Ref<const Eigen::VectorXd>& x_upper,
                                 const Eigen::Ref<const Eigen::VectorXd>& a_lower,
                                 const Eigen::Ref<const Eigen::VectorXd>& a_upper) const {
  if (g.size() != n_ || x_lower.size() != n_ || x_upper.size() != n_ || a_lower.size() != m_ ||
      a_upper.size() != m_) {
    return false;
  }
  return g.allFinite() && valid_limits(x_lower, x_upper) && valid_limits(a_lower, a_upper);
}

void QpSolver::load_problem(const Eigen::Ref<const Eigen::VectorXd>& g,
                            const Eigen::Ref<const Eigen::VectorXd>& x_lower,
                            const Eigen::Ref<const Eigen::VectorXd>& x_upper,
                            const Eigen::Ref<const Eigen::VectorXd>& a_lower,
                            const Eigen::Ref<const Eigen::VectorXd>& a_upper) {
  lower_.head(n_) = x_lower;
  upper_.head(n_) = x_upper;
  lower_.tail(m_) = a_lower;
  upper_.tail(m_) = a_upper;
  // H^{-1} is the leading n x n block of h_inv_c_ (C starts with I).
  x_free_.noalias() = h_inv_c_.leftCols(n_) * g;
  x_free_ = -x_free_;  // negating inside the product would need a temporary
  free_value_.head(n_) = x_free_;
  free_value_.tail(m_).noalias() = c_.bottomRows(m_) * x_free_;
}

void QpSolver::prepare_warm_start() {
  // Keep each previous member at the same limit if that limit still exists;
  // its multiplier restarts at zero, which is always dual feasible, and the
  // iteration drops members whose target multiplier has the wrong sign.
  for (int pos = ldl_.size() - 1; pos >= 0; --pos) {
    const int i = active_(pos);
    const int side = active_side_(pos);
    const bool equality = lower_(i) == upper_(i);
    const bool keep = equality || (side == kUpper && std::isfinite(upper_(i))) ||
                      (side == kLower && std::isfinite(lower_(i)));
    if (!keep) {
      remove_active(pos);
    } else {
      active_side_(pos) = equality ? kEquality : side;
    }
  }
  lambda_.head(ldl_.size()).setZero();
}

QpStatus QpSolver::iterate() {
  while (iterations_ < settings_.max_iterations) {
    ++iterations_;
    if (!solve_active_multipliers()) continue;  // a member was dropped
    update_constraint_values();
    int index = -1;
    int direction = 0;
    if (!most_violated(index, direction)) return QpStatus::kSolved;
    if (!add_constraint(index, direction)) return QpStatus::kInfeasible;
  }
  return QpStatus::kMaxIterations;
}

bool QpSolver::solve_active_multipliers() {
  // Returns true when the target multipliers are dual feasible (and taken);
  // false when a blocking member was dropped instead.
  const int size = ldl_.size();
  for (int pos = 0; pos < size; ++pos) {
    lambda_target_(pos) = free_value_(active_(pos)) - active_limit(pos);
  }
  ldl_.solve_in_place(lambda_target_);

  // Largest step t in [0, 1] from lambda towards the target that keeps every
  // multiplier's sign; the member that stops it is dropped.
  double step = 1.0;
  int blocking = -1;
  for (int pos = 0; pos < size; ++pos) {
    const int side = active_side_(pos);
    if (side == kEquality || side * lambda_target_(pos) >= -settings_.dual_tolerance) continue;
    const double t = lambda_(pos) / (lambda_(pos) - lambda_target_(pos));
    if (t < step) {
      step = t;
      blocking = pos;
    }
  }
  if (blocking < 0) {
    for (int pos = 0; pos < size; ++pos) {
      const int side = active_side_(pos);
      // Round a multiplier within the dual tolerance of zero but of the wrong sign to zero.
      lambda_(pos) = side * lambda_target_(pos) < 0.0 ? 0.0 : lambda_target_(pos);
    }
    return true;
  }
  step = std::max(step, 0.0);
  lambda_.head(size) += step * (lambda_target_.head(size) - lambda_.head(size));
  remove_active(blocking);
  return false;
}

void QpSolver::update_constraint_values() {
  // C x = C x_free - G(:, W) lambda.
  const int size = ldl_.size();
  value_ = free_value_;
  value_.noalias() -= active_gram_.leftCols(size) * lambda_.head(size);
}

bool QpSolver::most_violated(int& index, int& direction) {
  // Among inactive constraints violated by more than the primal tolerance,
  // the one farthest away in the metric of H: violation / |H^{-1/2} c_i|.
  // Infinite limits give -inf, active ones are masked to -inf.
  const double tolerance = settings_.primal_tolerance;
  score_ = ((value_ - upper_).cwiseMax(lower_ - value_).array() - tolerance)
               .matrix()
               .cwiseProduct(inverse_norm_) +
           active_mask_;
  Eigen::Index best = 0;
  if (!(score_.maxCoeff(&best) > 0.0)) return false;
  index = static_cast<int>(best);
  direction = value_(best) > upper_(best) ? kUpper : kLower;
  return true;
}

bool QpSolver::add_constraint(int index, int direction) {
  // direction: +1 if C_i x is above its upper limit, -1 if below its lower;
  // the new multiplier grows in that direction.
  const int side = lower_(index) == upper_(index) ? kEquality : direction;
  double added_multiplier = 0.0;
  while (!append_if_independent(index, side)) {
    // Row `index` = sum_k coefficients_k (row of W_k). Moving the multipliers
    // along p = (-direction * coefficients, direction) leaves x unchanged and
    // raises the dual objective; go until a member's multiplier reaches zero.
    const int size = ldl_.size();
    ldl_.staged_coefficients(coefficients_);
    double step = std::numeric_limits<double>::infinity();
    int blocking = -1;
    for (int pos = 0; pos < size; ++pos) {
      const int s = active_side_(pos);
      const double p = -direction * coefficients_(pos);
      if (s == kEquality || s * p >= 0.0) continue;
      const double t = lambda_(pos) / -p;
      if (t < step) {
        step = t;
        blocking = pos;
      }
    }
    if (blocking < 0) return false;  // the dual is unbounded: no feasible x
    step = std::max(step, 0.0);
    lambda_.head(size) -= (step * direction) * coefficients_.head(size);
    added_multiplier += step * direction;
    remove_active(blocking);
  }
  lambda_(ldl_.size() - 1) = added_multiplier;
  return true;
}

void QpSolver::remove_active(int position) {
  active_mask_(active_(position)) = 0.0;
  ldl_.remove(position);
  const int size = ldl_.size();
  for (int pos = position; pos < size; ++pos) {
    active_gram_.col(pos) = active_gram_.col(pos + 1);
    active_(pos) = active_(pos + 1);
    active_side_(pos) = active_side_(pos + 1);
    lambda_(pos) = lambda_(pos + 1);
  }
}

double QpSolver::active_limit(int position) const {
  const int i = active_(position);
  return active_side_(position) == kLower ? lower_(i) : upper_(i);
}

void QpSolver::compute_x() {
  x_ = x_free_;
  for (int pos = 0; pos < ldl_.size(); ++pos) {
    x_.noalias() -= lambda_(pos) * h_inv_c_.col(active_(pos));
  }
}

void QpSolver::refine(const Eigen::Ref<const Eigen::VectorXd>& g) {
  // x comes from lambda through H^{-1}; with an ill-conditioned H the active
  // rows can miss their limits by more than rounding. Then one step of
  // iterative refinement on the KKT system of the active set:
  //   [H C_W'; C_W 0] [dx; dl] = -[r_x; r_W],
  //   r_x = H x + g + C_W' lambda, r_W = C_W x - b_W,
  // solved as G_WW dl = r_W - C_W H^{-1} r_x, dx = -H^{-1} (r_x + C_W' dl).
  const int size = ldl_.size();
  double worst = 0.0;
  for (int pos = 0; pos < size; ++pos) {
    lambda_target_(pos) = c_.row(active_(pos)).dot(x_) - active_limit(pos);
    worst = std::max(worst, std::abs(lambda_target_(pos)));
  }
  if (worst <= kRefineAbove * settings_.primal_tolerance) return;

  residual_.noalias() = h_ * x_;
  residual_ += g;
  for (int pos = 0; pos < size; ++pos) {
    residual_.noalias() += lambda_(pos) * c_.row(active_(pos)).transpose();
  }
  correction_.noalias() = h_inv_c_.leftCols(n_) * residual_;  // H^{-1} r_x
  for (int pos = 0; pos < size; ++pos) {
    lambda_target_(pos) -= c_.row(active_(pos)).dot(correction_);
  }
  ldl_.solve_in_place(lambda_target_);  // dl
  x_ -= correction_;
  for (int pos = 0; pos < size; ++pos) {
    x_.noalias() -= lambda_target_(pos) * h_inv_c_.col(active_(pos));
    const double refined = lambda_(pos) + lambda_target_(pos);
    lambda_(pos) = active_side_(pos) * refined < 0.0 ? 0.0 : refined;
  }
}

void QpSolver::write_multipliers() {
  w_.setZero();
  z_.setZero();
  for (int pos = 0; pos < ldl_.size(); ++pos) {
    const int i = active_(pos);
    if (i < n_) {
      w_(i) = lambda_(pos);
    } else {
      z_(i - n_) = lambda_(pos);
    }
  }
}

int QpSolver::active_count() const {
  return ldl_.size();
}

bool QpSolver::active_set(Eigen::Ref<Eigen::VectorXi> bound_sides,
                          Eigen::Ref<Eigen::VectorXi> row_sides) const {
  if (bound_sides.size() != n_ || row_sides.size() != m_) return false;
  bound_sides.setZero();
  row_sides.setZero();
  for (int pos = 0; pos < ldl_.size(); ++pos) {
    const int i = active_(pos);
    const int side = active_side_(pos) == kLower ? kLower : kUpper;
    if (i < n_) {
      bound_sides(i) = side;
    } else {
      row_sides(i - n_) = side;
    }
  }
  return true;
}

bool QpSolver::set_warm_start(const Eigen::Ref<const Eigen::VectorXi>& bound_sides,
                              const Eigen::Ref<const Eigen::VectorXi>& row_sides) {
  clear_warm_start();
  if (!ready_ || bound_sides.size() != n_ || row_sides.size() != m_ ||
      (bound_sides.cwiseAbs().array() > 1).any() || (row_sides.cwiseAbs().array() > 1).any()) {
    return false;
  }
  for (int i = 0; i < total(); ++i) {
    const int side = i < n_ ? bound_sides(i) : row_sides(i - n_);
    if (side != 0) append_if_independent(i, side);
  }
  lambda_.head(ldl_.size()).setZero();
  return true;
}

bool QpSolver::append_if_independent(int index, int side) {
  // Leaves the row staged in ldl_ when it is dependent (see add_constraint).
  const int size = ldl_.size();
  for (int pos = 0; pos < size; ++pos) cross_(pos) = gram_(active_(pos), index);
  const double diag = gram_(index, index);
  const double schur = ldl_.stage(cross_, diag);
  if (size == ldl_.capacity() || schur <= kDependentRow * diag) return false;
  ldl_.append_staged();
  active_(size) = index;
  active_side_(size) = side;
  lambda_(size) = 0.0;
  active_mask_(index) = -std::numeric_limits<double>::infinity();
  active_gram_.col(size) = gram_.col(index);
  return true;
}

void QpSolver::clear_warm_start() {
  for (int pos = 0; pos < ldl_.size(); ++pos) active_mask_(active_(pos)) = 0.0;
  ldl_.clear();
}

QpStatus QpSolver::finish(QpStatus status) {
  status_ = status;
  return status;
}

}  // namespace craned::qp
