// A dense, strictly convex QP solver for small MPC problems (dual active set
// in the Goldfarb-Idnani family), sized once and allocation-free per solve.
//
//   minimise    1/2 x' H x + g' x
//   subject to  x_lower <= x <= x_upper             (simple bounds)
//               a_lower <= A x <= a_upper           (general rows; a_lower == a_upper: equality)
//
// H (n x n, symmetric positive definite) and A (m x n) are fixed at setup();
// g and all limits change per solve, which is what an MPC needs: factorisations
// of H and of A are done once. Infinite limits (+-inf) disable a side.
// A solve warm-starts from the previous solve's active set.
//
// Threads: setup() at configure time; solve() is real-time safe (no
// allocation, no locks, no I/O) and may be called from the control cycle.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace craned::qp {

enum class QpStatus : std::uint8_t {
  kSolved = 0,
  kInfeasible,     ///< no x satisfies the constraints
  kMaxIterations,  ///< iteration cap reached; x() is the last iterate (not optimal)
  kNotConvex,      ///< H not symmetric positive definite (setup)
  kInvalidInput,   ///< wrong sizes, NaN, lower > upper, or solve() before setup()
};

const char* to_string(QpStatus s);

struct QpSettings {
  int max_iterations = 500;
  /// Constraint violation accepted at the solution (absolute, on rows as given).
  double primal_tolerance = 1e-10;
  /// Multipliers below this (in magnitude) count as zero when dropping constraints.
  double dual_tolerance = 1e-12;
  /// Start from the previous solve's active set.
  bool warm_start = true;
};

class QpSolver {
 public:
  /// Reserves every buffer for n variables and m general rows (m may be 0).
  QpSolver(int num_variables, int num_constraints, QpSettings settings = {});

  /// Stores and factorises H and A. Not real-time (may allocate the first time
  /// only if sizes do not match the constructor's: that is an error instead).
  QpStatus setup(const Eigen::Ref<const Eigen::MatrixXd>& H,
                 const Eigen::Ref<const Eigen::MatrixXd>& A);

  /// Solves with the stored H and A. Sizes: g, x_lower, x_upper: n;
  /// a_lower, a_upper: m. Real-time safe.
  QpStatus solve(const Eigen::Ref<const Eigen::VectorXd>& g,
                 const Eigen::Ref<const Eigen::VectorXd>& x_lower,
                 const Eigen::Ref<const Eigen::VectorXd>& x_upper,
                 const Eigen::Ref<const Eigen::VectorXd>& a_lower,
                 const Eigen::Ref<const Eigen::VectorXd>& a_upper);

  /// The solution of the last solve.
  const Eigen::VectorXd& x() const { return x_; }
  /// Multipliers, with the stationarity condition
  ///   H x + g + A' z + w = 0,
  /// z_i > 0 only where row i is at a_upper, z_i < 0 only where at a_lower,
  /// and likewise w_j for the bounds of x_j. Zero where inactive.
  const Eigen::VectorXd& bound_multipliers() const { return w_; }
  const Eigen::VectorXd& constraint_multipliers() const { return z_; }
  int iterations() const { return iterations_; }
  QpStatus status() const { return status_; }
  /// Number of active constraints (bounds + rows) at the last solution.
  int active_count() const;
  /// Forget the warm start (e.g. after a mode change).
  void clear_warm_start();

  int num_variables() const { return n_; }
  int num_constraints() const { return m_; }

 private:
  struct Impl;
  int n_;
  int m_;
  QpSettings settings_;
  Eigen::VectorXd x_, w_, z_;
  int iterations_ = 0;
  QpStatus status_ = QpStatus::kInvalidInput;
  // The implementation's workspace: declare every buffer here (or in a
  // private struct held by value), all sized in the constructor.
};

}  // namespace craned::qp
