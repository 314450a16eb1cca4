// Random and hand-made QPs for the solver tests, generated from fixed seeds so
// a failure is reproducible, and a checker of the KKT conditions in the
// solver's multiplier convention (H x + g + A' z + w = 0).
#pragma once

#include <Eigen/Core>
#include <random>

#include "craned/qp/qp_solver.hpp"

namespace craned::qp::testing {

struct Problem {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, x_lower, x_upper, a_lower, a_upper;
  Eigen::VectorXd x_feasible;  ///< a point satisfying every constraint (if known)
  int n() const { return static_cast<int>(H.rows()); }
  int m() const { return static_cast<int>(A.rows()); }
};

/// Worst KKT residuals of a solution, each relative to the problem's scale.
struct Kkt {
  double stationarity = 0;     ///< |H x + g + A' z + w|
  double primal = 0;           ///< limits exceeded
  double dual_sign = 0;        ///< a multiplier pushing a side that is infinite
  double complementarity = 0;  ///< multiplier times distance to its limit
  double worst() const;
};

Kkt check_kkt(const Problem& p, const Eigen::VectorXd& x, const Eigen::VectorXd& w,
              const Eigen::VectorXd& z);
Kkt check_kkt(const Problem& p, const QpSolver& solver);

class ProblemGenerator {
 public:
  explicit ProblemGenerator(unsigned seed) : rng_(seed) {}
  /// A feasible problem with n variables and m rows: random SPD H, random
  /// bounds (two-sided, one-sided or free), random rows (two-sided,
  /// one-sided, or, for up to n/4 of them, equalities), all around a random
  /// feasible point; g pulls the minimiser outside so constraints bind.
  Problem feasible(int n, int m);
  /// `p` with g and the finite inequality limits moved by up to `size`,
  /// never past p.x_feasible (so the problem stays feasible).
  Problem perturbed(const Problem& p, double size);
  int uniform_int(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  double normal() { return std::normal_distribution<double>(0.0, 1.0)(rng_); }
  Eigen::MatrixXd normal_matrix(int rows, int cols);
  Eigen::MatrixXd spd_matrix(int n);

 private:
  std::mt19937 rng_;
};

QpStatus solve(QpSolver& solver, const Problem& p);
/// setup() then solve().
QpStatus setup_and_solve(QpSolver& solver, const Problem& p);

}  // namespace craned::qp::testing
