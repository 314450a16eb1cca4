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

#include "craned/qp/detail/gram_ldl.hpp"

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

  /// Stores and factorises H and A (sizes must match the constructor's, else
  /// kInvalidInput; kNotConvex if H is not symmetric positive definite).
  /// Not real-time (O((n+m)^2 n)). Clears the warm start.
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
  /// The active set of the last solve (also the next solve's warm start):
  /// per bound / row, +1 at the upper limit (and at an equality), -1 at the
  /// lower limit, 0 inactive. Sizes n and m, else nothing is written and false
  /// is returned. Real-time safe.
  bool active_set(Eigen::Ref<Eigen::VectorXi> bound_sides,
                  Eigen::Ref<Eigen::VectorXi> row_sides) const;
  /// Replaces the warm start of the next solve by the given sides (encoding as
  /// in active_set()), e.g. the last active set shifted one step along an MPC
  /// horizon. Constraints linearly dependent on earlier ones (bounds first,
  /// then rows in order) are left out. False, and the warm start cleared, on
  /// wrong sizes, values other than -1/0/+1, or before setup(). Real-time safe.
  bool set_warm_start(const Eigen::Ref<const Eigen::VectorXi>& bound_sides,
                      const Eigen::Ref<const Eigen::VectorXi>& row_sides);

  int num_variables() const { return n_; }
  int num_constraints() const { return m_; }

 private:
  // Constraints are numbered i = 0..n-1 for the bounds of x_i, then
  // i = n..n+m-1 for the general rows; C = [I; A] stacks their normals.
  // The solver works on the dual of the problem shifted to the unconstrained
  // minimiser x_free = -H^{-1} g: the multipliers lambda_W of the active set W
  // solve G_WW lambda = C_W x_free - b_W with G = C H^{-1} C', and
  // x = x_free - H^{-1} C_W' lambda_W (see qp_solver.cpp).
  int total() const { return n_ + m_; }
  bool valid_solve_input(const Eigen::Ref<const Eigen::VectorXd>& g,
                         const Eigen::Ref<const Eigen::VectorXd>& x_lower,
                         const Eigen::Ref<const Eigen::VectorXd>& x_upper,
                         const Eigen::Ref<const Eigen::VectorXd>& a_lower,
                         const Eigen::Ref<const Eigen::VectorXd>& a_upper) const;
  void load_problem(const Eigen::Ref<const Eigen::VectorXd>& g,
                    const Eigen::Ref<const Eigen::VectorXd>& x_lower,
                    const Eigen::Ref<const Eigen::VectorXd>& x_upper,
                    const Eigen::Ref<const Eigen::VectorXd>& a_lower,
                    const Eigen::Ref<const Eigen::VectorXd>& a_upper);
  void prepare_warm_start();
  QpStatus iterate();
  bool solve_active_multipliers();
  void update_constraint_values();
  bool most_violated(int& index, int& direction);
  bool add_constraint(int index, int direction);
  bool append_if_independent(int index, int side);
  void remove_active(int position);
  double active_limit(int position) const;
  void compute_x();
  void refine(const Eigen::Ref<const Eigen::VectorXd>& g);
  void write_multipliers();

  QpStatus finish(QpStatus status);

  int n_;
  int m_;
  QpSettings settings_;
  Eigen::VectorXd x_, w_, z_;
  int iterations_ = 0;
  QpStatus status_ = QpStatus::kInvalidInput;
  bool ready_ = false;  ///< setup() succeeded

  // Fixed by setup().
  using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajorMatrix c_;              ///< (n+m) x n: C = [I; A]
  Eigen::MatrixXd h_;             ///< n x n: H
  Eigen::MatrixXd factor_;        ///< n x n: Cholesky factor storage of H
  Eigen::MatrixXd h_inv_c_;       ///< n x (n+m): H^{-1} C'
  Eigen::MatrixXd gram_;          ///< (n+m) x (n+m): G = C H^{-1} C'
  Eigen::VectorXd inverse_norm_;  ///< n+m: 1 / sqrt(G_ii), to rank violations

  // Per solve.
  Eigen::VectorXd lower_, upper_;  ///< (n+m) limits of C x
  Eigen::VectorXd x_free_;         ///< n: -H^{-1} g
  Eigen::VectorXd free_value_;     ///< n+m: C x_free
  Eigen::VectorXd value_;          ///< n+m: C x at the current multipliers

  // The active set W, in the order of the factorisation (kept between solves).
  detail::GramLdl ldl_;
  Eigen::VectorXi active_;         ///< constraint index of each active position
  Eigen::VectorXi active_side_;    ///< -1 lower, +1 upper, 0 equality
  Eigen::VectorXd active_mask_;    ///< n+m: -inf where active, else 0 (masks the scan)
  Eigen::MatrixXd active_gram_;    ///< (n+m) x n: G(:, W) in active order
  Eigen::VectorXd score_;          ///< n+m: violation scan buffer
  Eigen::VectorXd lambda_;         ///< multiplier of each active position
  Eigen::VectorXd lambda_target_;  ///< G_WW^{-1}(C_W x_free - b_W)
  Eigen::VectorXd cross_;          ///< G(W, j) of a candidate row j
  Eigen::VectorXd coefficients_;   ///< G_WW^{-1} G(W, j) of a dependent row j
  Eigen::VectorXd residual_;       ///< n: stationarity residual (refinement)
  Eigen::VectorXd correction_;     ///< n: H^{-1} residual_ (refinement)
};

}  // namespace craned::qp
