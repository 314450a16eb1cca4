// KKT conditions on random problems, and warm versus cold starts.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>

#include "qp_test_problems.hpp"

namespace craned::qp::testing {
namespace {

constexpr double kKktTolerance = 1e-8;

TEST(QpRandom, SatisfiesKktOnHundredsOfProblems) {
  ProblemGenerator gen(20261212);
  int constrained = 0;
  for (int trial = 0; trial < 320; ++trial) {
    const int n = gen.uniform_int(5, 80);
    const int m = gen.uniform_int(0, 3 * n / 2);
    const Problem p = gen.feasible(n, m);
    QpSolver solver(n, m);
    ASSERT_EQ(setup_and_solve(solver, p), QpStatus::kSolved)
        << "trial " << trial << " n " << n << " m " << m;
    const Kkt k = check_kkt(p, solver);
    EXPECT_LE(k.stationarity, kKktTolerance) << "trial " << trial;
    EXPECT_LE(k.primal, kKktTolerance) << "trial " << trial;
    EXPECT_LE(k.dual_sign, kKktTolerance) << "trial " << trial;
    EXPECT_LE(k.complementarity, kKktTolerance) << "trial " << trial;
    if (solver.active_count() > 0) ++constrained;
  }
  // The generator is meant to make constraints bind: guard against it not doing so.
  EXPECT_GE(constrained, 300);
}

TEST(QpRandom, SatisfiesKktWithIllConditionedHessians) {
  // Condensed MPC Hessians span many decades; here up to 1e8.
  ProblemGenerator gen(31);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = gen.uniform_int(5, 60);
    const int m = gen.uniform_int(0, n);
    Problem p = gen.feasible(n, m);
    const Eigen::MatrixXd q = gen.normal_matrix(n, n).householderQr().householderQ();
    Eigen::VectorXd eigenvalues(n);
    for (int j = 0; j < n; ++j) eigenvalues(j) = std::pow(10.0, gen.uniform(-4.0, 4.0));
    p.H = q * eigenvalues.asDiagonal() * q.transpose();
    p.H = 0.5 * (p.H + p.H.transpose()).eval();
    QpSolver solver(n, m);
    ASSERT_EQ(setup_and_solve(solver, p), QpStatus::kSolved) << "trial " << trial;
    EXPECT_LE(check_kkt(p, solver).worst(), kKktTolerance) << "trial " << trial;
  }
}

TEST(QpRandom, WarmStartGivesTheColdSolutionOnPerturbedSequences) {
  ProblemGenerator gen(7);
  QpSettings cold_settings;
  cold_settings.warm_start = false;
  int warm_iterations = 0;
  int cold_iterations = 0;
  for (int sequence = 0; sequence < 30; ++sequence) {
    const int n = gen.uniform_int(5, 60);
    const int m = gen.uniform_int(0, n);
    Problem p = gen.feasible(n, m);
    QpSolver warm(n, m);
    QpSolver cold(n, m, cold_settings);
    ASSERT_EQ(warm.setup(p.H, p.A), QpStatus::kSolved);
    ASSERT_EQ(cold.setup(p.H, p.A), QpStatus::kSolved);
    for (int step = 0; step < 20; ++step) {
      p = gen.perturbed(p, 0.05);
      ASSERT_EQ(solve(warm, p), QpStatus::kSolved) << "sequence " << sequence << " step " << step;
      ASSERT_EQ(solve(cold, p), QpStatus::kSolved) << "sequence " << sequence << " step " << step;
      const double scale = 1.0 + cold.x().cwiseAbs().maxCoeff();
      EXPECT_LE((warm.x() - cold.x()).cwiseAbs().maxCoeff(), 1e-8 * scale)
          << "sequence " << sequence << " step " << step;
      EXPECT_LE(check_kkt(p, warm).worst(), kKktTolerance);
      warm_iterations += warm.iterations();
      cold_iterations += cold.iterations();
    }
  }
  // Small perturbations: the previous active set is nearly right.
  EXPECT_LT(warm_iterations, cold_iterations);
}

TEST(QpRandom, WarmStartSurvivesChangedLimitKinds) {
  // Limits that become infinite, equalities that become inequalities and back.
  ProblemGenerator gen(99);
  const int n = 20, m = 25;
  Problem p = gen.feasible(n, m);
  QpSolver warm(n, m);
  ASSERT_EQ(setup_and_solve(warm, p), QpStatus::kSolved);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (int round = 0; round < 10; ++round) {
    Problem q = p;
    const Eigen::VectorXd v = q.A * q.x_feasible;
    for (int j = 0; j < n; ++j) {
      if (gen.uniform_int(0, 3) == 0) q.x_upper(j) = kInf;
      if (gen.uniform_int(0, 3) == 0) q.x_lower(j) = -kInf;
    }
    for (int i = 0; i < m; ++i) {
      const int kind = gen.uniform_int(0, 4);
      if (kind == 0) q.a_lower(i) = q.a_upper(i) = v(i);
      if (kind == 1) q.a_upper(i) = kInf;
      if (kind == 2) q.a_lower(i) = std::min(q.a_lower(i), v(i)) - 0.1;
    }
    ASSERT_EQ(solve(warm, q), QpStatus::kSolved) << "round " << round;
    EXPECT_LE(check_kkt(q, warm).worst(), kKktTolerance) << "round " << round;
    QpSolver cold(n, m);
    ASSERT_EQ(setup_and_solve(cold, q), QpStatus::kSolved);
    EXPECT_LE((warm.x() - cold.x()).cwiseAbs().maxCoeff(),
              1e-8 * (1.0 + cold.x().cwiseAbs().maxCoeff()));
  }
}

TEST(QpRandom, ExplicitWarmStartRoundTripsAndStaysCorrect) {
  ProblemGenerator gen(41);
  const int n = 30, m = 30;
  const Problem p = gen.feasible(n, m);
  QpSolver solver(n, m);
  ASSERT_EQ(setup_and_solve(solver, p), QpStatus::kSolved);
  Eigen::VectorXi bounds(n), rows_sides(m);
  ASSERT_TRUE(solver.active_set(bounds, rows_sides));
  EXPECT_EQ(bounds.cwiseAbs().sum() + rows_sides.cwiseAbs().sum(), solver.active_count());
  const Eigen::VectorXd x = solver.x();

  // The optimal active set as warm start: one iteration, same solution.
  ASSERT_TRUE(solver.set_warm_start(bounds, rows_sides));
  ASSERT_EQ(solve(solver, p), QpStatus::kSolved);
  EXPECT_EQ(solver.iterations(), 1);
  EXPECT_LE((solver.x() - x).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + x.cwiseAbs().maxCoeff()));

  // A wrong warm start (every bound at its upper limit, every row at its lower) still solves.
  for (int j = 0; j < n; ++j) bounds(j) = 1;
  for (int i = 0; i < m; ++i) rows_sides(i) = -1;
  ASSERT_TRUE(solver.set_warm_start(bounds, rows_sides));
  ASSERT_EQ(solve(solver, p), QpStatus::kSolved);
  EXPECT_LE((solver.x() - x).cwiseAbs().maxCoeff(), 1e-8 * (1.0 + x.cwiseAbs().maxCoeff()));
  EXPECT_LE(check_kkt(p, solver).worst(), kKktTolerance);

  bounds(0) = 2;
  EXPECT_FALSE(solver.set_warm_start(bounds, rows_sides));
  EXPECT_FALSE(solver.set_warm_start(Eigen::VectorXi::Zero(n - 1), rows_sides));
  EXPECT_EQ(solver.active_count(), 0);
}

}  // namespace
}  // namespace craned::qp::testing
