// Hand-made cases: the multiplier convention, degenerate and redundant
// constraints, infeasibility, the iteration cap and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "qp_test_problems.hpp"

namespace craned::qp::testing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kKktTolerance = 1e-8;

Eigen::VectorXd vec(std::initializer_list<double> values) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) v(i++) = x;
  return v;
}

/// min 1/2 |x - target|^2 over a free box, with the given rows.
Problem distance_problem(const Eigen::VectorXd& target, const Eigen::MatrixXd& A,
                         const Eigen::VectorXd& a_lower, const Eigen::VectorXd& a_upper) {
  const int n = static_cast<int>(target.size());
  Problem p;
  p.H = Eigen::MatrixXd::Identity(n, n);
  p.g = -target;
  p.x_lower = Eigen::VectorXd::Constant(n, -kInf);
  p.x_upper = Eigen::VectorXd::Constant(n, kInf);
  p.A = A;
  p.a_lower = a_lower;
  p.a_upper = a_upper;
  return p;
}

Eigen::MatrixXd rows(int n, std::initializer_list<std::initializer_list<double>> values) {
  Eigen::MatrixXd a(static_cast<Eigen::Index>(values.size()), n);
  Eigen::Index i = 0;
  for (const auto& row : values) {
    Eigen::Index j = 0;
    for (double x : row) a(i, j++) = x;
    ++i;
  }
  return a;
}

void expect_solution(const Problem& p, const Eigen::VectorXd& expected) {
  QpSolver solver(p.n(), p.m());
  ASSERT_EQ(setup_and_solve(solver, p), QpStatus::kSolved);
  EXPECT_LE((solver.x() - expected).cwiseAbs().maxCoeff(), 1e-10) << solver.x().transpose();
  EXPECT_LE(check_kkt(p, solver).worst(), kKktTolerance);
}

TEST(QpCases, UnconstrainedMinimiser) {
  const Problem p = distance_problem(vec({1.0, -2.0, 3.0}), Eigen::MatrixXd(0, 3),
                                     Eigen::VectorXd(0), Eigen::VectorXd(0));
  QpSolver solver(3, 0);
  ASSERT_EQ(setup_and_solve(solver, p), QpStatus::kSolved);
  EXPECT_LE((solver.x() - vec({1.0, -2.0, 3.0})).norm(), 1e-14);
  EXPECT_EQ(solver.active_count(), 0);
  EXPECT_EQ(solver.iterations(), 1);
}

TEST(QpCases, MultiplierSignsFollowTheHeaderConvention) {
  // min 1/2 x^2 - 2 x with x <= 1 as a bound: H x + g + w = 0 gives w = +1.
  Problem p =
      distance_problem(vec({2.0}), Eigen::MatrixXd(0, 1), Eigen::VectorXd(0), Eigen::VectorXd(0));
  p.x_upper(0) = 1.0;
  QpSolver bound(1, 0);
  ASSERT_EQ(setup_and_solve(bound, p), QpStatus::kSolved);
  EXPECT_NEAR(bound.x()(0), 1.0, 1e-14);
  EXPECT_NEAR(bound.bound_multipliers()(0), 1.0, 1e-14);

  // The same at a lower row: min 1/2 x^2 + 2 x with -1 <= x: z = -1.
  const Problem q = distance_problem(vec({-2.0}), rows(1, {{1.0}}), vec({-1.0}), vec({kInf}));
  QpSolver row(1, 1);
  ASSERT_EQ(setup_and_solve(row, q), QpStatus::kSolved);
  EXPECT_NEAR(row.x()(0), -1.0, 1e-14);
  EXPECT_NEAR(row.constraint_multipliers()(0), -1.0, 1e-14);
  EXPECT_EQ(row.bound_multipliers()(0), 0.0);
}

TEST(QpCases, SeveralConstraintsActiveAtAVertex) {
  // Target (2, 2); x0 <= 1, x1 <= 1 (bounds) and x0 + x1 <= 2 all meet at (1, 1).
  Problem p = distance_problem(vec({2.0, 2.0}), rows(2, {{1.0, 1.0}}), vec({-kInf}), vec({2.0}));
  p.x_upper = vec({1.0, 1.0});
  expect_solution(p, vec({1.0, 1.0}));
}

TEST(QpCases, DuplicatedRows) {
  const Problem p = distance_problem(vec({2.0, 0.0}), rows(2, {{1.0, 0.0}, {1.0, 0.0}, {1.0, 0.0}}),
                                     vec({-kInf, -kInf, -kInf}), vec({1.0, 1.0, 1.0}));
  expect_solution(p, vec({1.0, 0.0}));
}

TEST(QpCases, LinearlyDependentActiveRows) {
  // Row 3 = row 1 + row 2, and all three hold with equality at (1, 1, z).
  const Problem p =
      distance_problem(vec({3.0, 3.0, 0.5}), rows(3, {{1, 0, 0}, {0, 1, 0}, {1, 1, 0}}),
                       vec({-kInf, -kInf, -kInf}), vec({1.0, 1.0, 2.0}));
  expect_solution(p, vec({1.0, 1.0, 0.5}));
  // Ordered so that the dependent row is the most violated and enters first.
  const Problem q =
      distance_problem(vec({3.0, 3.0, 0.5}), rows(3, {{1, 1, 0}, {1, 0, 0}, {0, 1, 0}}),
                       vec({-kInf, -kInf, -kInf}), vec({2.0, 1.0, 1.0}));
  expect_solution(q, vec({1.0, 1.0, 0.5}));
}

TEST(QpCases, DependentEqualities) {
  const Problem p = distance_problem(vec({2.0, 2.0}), rows(2, {{1, 1}, {2, 2}, {1, 1}}),
                                     vec({1.0, 2.0, 1.0}), vec({1.0, 2.0, 1.0}));
  expect_solution(p, vec({0.5, 0.5}));
}

TEST(QpCases, RedundantConstraints) {
  // x0 <= 1 as a bound, as a row, scaled, and looser copies.
  Problem p = distance_problem(vec({3.0, 0.0}), rows(2, {{1, 0}, {2, 0}, {1, 0}, {-1, 0}}),
                               vec({-kInf, -kInf, -kInf, -10.0}), vec({1.0, 2.0, 5.0, 10.0}));
  p.x_upper(0) = 1.0;
  expect_solution(p, vec({1.0, 0.0}));
}

TEST(QpCases, DegenerateConstructedOptimum) {
  // x* is made optimal with more active constraints than variables:
  // n independent rows (some with zero multipliers), duplicates, sums of pairs,
  // and active bounds; the strictly convex problem's unique solution is x*.
  ProblemGenerator gen(5);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = gen.uniform_int(3, 30);
    Problem p;
    p.H = gen.spd_matrix(n);
    Eigen::VectorXd x_star(n);
    for (int j = 0; j < n; ++j) x_star(j) = gen.uniform(-1, 1);
    const Eigen::MatrixXd base = gen.normal_matrix(n, n);
    const int extra = n / 2;
    const int m = n + 2 * extra + 5;
    p.A.resize(m, n);
    p.A.topRows(n) = base;
    for (int k = 0; k < extra; ++k) {
      p.A.row(n + k) = base.row(gen.uniform_int(0, n - 1));  // duplicate
      p.A.row(n + extra + k) =
          base.row(gen.uniform_int(0, n - 1)) + base.row(gen.uniform_int(0, n - 1));  // sum
    }
    p.A.bottomRows(5) = gen.normal_matrix(5, n);  // inactive
    const Eigen::VectorXd v = p.A * x_star;
    p.a_lower = Eigen::VectorXd::Constant(m, -kInf);
    p.a_upper = v;
    p.a_upper.tail(5).array() += 1.0;
    Eigen::VectorXd z = Eigen::VectorXd::Zero(m);
    for (int i = 0; i < n; ++i) z(i) = gen.uniform_int(0, 2) == 0 ? 0.0 : gen.uniform(0.1, 2.0);
    p.x_lower = Eigen::VectorXd::Constant(n, -kInf);
    p.x_upper = Eigen::VectorXd::Constant(n, kInf);
    Eigen::VectorXd w = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < n; j += 3) {
      p.x_lower(j) = x_star(j);
      w(j) = -gen.uniform(0.0, 1.0);
    }
    p.g = -(p.H * x_star) - p.A.transpose() * z - w;

    QpSolver solver(n, m);
    ASSERT_EQ(setup_and_solve(solver, p), QpStatus::kSolved) << "trial " << trial;
    EXPECT_LE((solver.x() - x_star).cwiseAbs().maxCoeff(), 1e-8) << "trial " << trial;
    EXPECT_LE(check_kkt(p, solver).worst(), kKktTolerance) << "trial " << trial;
  }
}

TEST(QpCases, ContradictoryBoundAndRowIsInfeasible) {
  Problem p = distance_problem(vec({0.0, 0.0}), rows(2, {{1, 0}}), vec({-kInf}), vec({0.0}));
  p.x_lower(0) = 1.0;
  p.x_upper(0) = 2.0;
  QpSolver solver(2, 1);
  EXPECT_EQ(setup_and_solve(solver, p), QpStatus::kInfeasible);
  EXPECT_EQ(solver.status(), QpStatus::kInfeasible);
}

TEST(QpCases, ContradictoryRowsAreInfeasible) {
  const Problem p = distance_problem(vec({0.0, 0.0}), rows(2, {{1, 1}, {1, 1}}), vec({3.0, -kInf}),
                                     vec({kInf, 1.0}));
  QpSolver solver(2, 2);
  EXPECT_EQ(setup_and_solve(solver, p), QpStatus::kInfeasible);
}

TEST(QpCases, InconsistentEqualitiesAreInfeasible) {
  const Problem p = distance_problem(vec({0.0, 0.0}), rows(2, {{1, 1}, {1, -1}, {1, 0}}),
                                     vec({1.0, 0.0, 0.9}), vec({1.0, 0.0, 0.9}));
  QpSolver solver(2, 3);
  EXPECT_EQ(setup_and_solve(solver, p), QpStatus::kInfeasible);
}

TEST(QpCases, InfeasibleCombinationsOfRandomRowsAndABox) {
  // Inside the box [-1, 1]^n, a' x <= |a|_1; demanding a' x >= |a|_1 + 0.5
  // with other random rows present is infeasible.
  ProblemGenerator gen(11);
  for (int trial = 0; trial < 30; ++trial) {
    const int n = gen.uniform_int(2, 40);
    const int m = gen.uniform_int(1, n);
    Problem p = gen.feasible(n, m);
    p.x_lower = Eigen::VectorXd::Constant(n, -1.0);
    p.x_upper = Eigen::VectorXd::Constant(n, 1.0);
    p.a_lower.setConstant(-kInf);
    p.a_upper.setConstant(kInf);
    const int i = gen.uniform_int(0, m - 1);
    p.a_lower(i) = p.A.row(i).cwiseAbs().sum() + 0.5;
    QpSolver solver(n, m);
    EXPECT_EQ(setup_and_solve(solver, p), QpStatus::kInfeasible) << "trial " << trial;
  }
}

TEST(QpCases, SolvesAgainAfterAnInfeasibleProblem) {
  ProblemGenerator gen(3);
  Problem p = gen.feasible(10, 8);
  QpSolver solver(10, 8);
  ASSERT_EQ(setup_and_solve(solver, p), QpStatus::kSolved);
  Problem bad = p;
  bad.a_lower(0) = bad.a_upper(0) = 1e3;  // with the bounds, out of reach
  bad.x_lower.setConstant(-1.0);
  bad.x_upper.setConstant(1.0);
  EXPECT_EQ(solve(solver, bad), QpStatus::kInfeasible);
  ASSERT_EQ(solve(solver, p), QpStatus::kSolved);
  EXPECT_LE(check_kkt(p, solver).worst(), kKktTolerance);
}

TEST(QpCases, IterationCapGivesMaxIterations) {
  ProblemGenerator gen(13);
  const Problem p = gen.feasible(40, 60);
  QpSolver uncapped(40, 60);
  ASSERT_EQ(setup_and_solve(uncapped, p), QpStatus::kSolved);
  ASSERT_GT(uncapped.iterations(), 3);
  QpSettings settings;
  settings.max_iterations = 3;
  QpSolver capped(40, 60, settings);
  EXPECT_EQ(setup_and_solve(capped, p), QpStatus::kMaxIterations);
  EXPECT_EQ(capped.iterations(), 3);
  EXPECT_TRUE(capped.x().allFinite());
}

TEST(QpCases, NonPositiveDefiniteHessianIsNotConvex) {
  QpSolver solver(2, 0);
  const Eigen::MatrixXd none(0, 2);
  EXPECT_EQ(solver.setup(vec({1.0, -1.0}).asDiagonal().toDenseMatrix(), none),
            QpStatus::kNotConvex);
  EXPECT_EQ(solver.setup(rows(2, {{1, 1}, {1, 1}}), none), QpStatus::kNotConvex);  // singular
  EXPECT_EQ(solver.setup(rows(2, {{2, 1}, {0, 2}}), none), QpStatus::kNotConvex);  // not symmetric
  EXPECT_EQ(solver.setup(Eigen::MatrixXd::Zero(2, 2), none), QpStatus::kNotConvex);
  // A failed setup leaves no problem to solve.
  EXPECT_EQ(
      solver.solve(vec({0, 0}), vec({-1, -1}), vec({1, 1}), Eigen::VectorXd(0), Eigen::VectorXd(0)),
      QpStatus::kInvalidInput);
}

TEST(QpCases, BadInputIsInvalid) {
  const Problem p = distance_problem(vec({1.0, 1.0}), rows(2, {{1, 1}}), vec({-1.0}), vec({1.0}));
  QpSolver solver(2, 1);
  EXPECT_EQ(solve(solver, p), QpStatus::kInvalidInput);  // before setup
  EXPECT_EQ(solver.setup(Eigen::MatrixXd::Identity(3, 3), p.A), QpStatus::kInvalidInput);
  EXPECT_EQ(solver.setup(p.H, rows(3, {{1, 1, 1}})), QpStatus::kInvalidInput);
  EXPECT_EQ(solver.setup(p.H, rows(2, {{1, 1}, {1, 0}})), QpStatus::kInvalidInput);
  EXPECT_EQ(solver.setup(rows(2, {{1, 0}, {0, kNaN}}), p.A), QpStatus::kInvalidInput);
  ASSERT_EQ(solver.setup(p.H, p.A), QpStatus::kSolved);

  auto solve_with = [&](auto change) {
    Problem q = p;
    change(q);
    return solve(solver, q);
  };
  EXPECT_EQ(solve_with([](Problem&) {}), QpStatus::kSolved);
  EXPECT_EQ(solve_with([](Problem& q) { q.g(1) = kNaN; }), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.g = vec({1.0}); }), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.x_lower = vec({0, 0, 0}); }), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.a_upper = vec({1, 1}); }), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.x_upper(0) = kNaN; }), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.a_lower(0) = kNaN; }), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.x_lower(0) = 2.0, q.x_upper(0) = 1.0; }),
            QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.a_lower(0) = 2.0; }), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.x_lower(1) = kInf; }), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem& q) { q.a_upper(0) = -kInf; }), QpStatus::kInvalidInput);
  EXPECT_EQ(solver.status(), QpStatus::kInvalidInput);
  EXPECT_EQ(solve_with([](Problem&) {}), QpStatus::kSolved);
}

TEST(QpCases, StatusNames) {
  EXPECT_STREQ(to_string(QpStatus::kSolved), "solved");
  EXPECT_STREQ(to_string(QpStatus::kInfeasible), "infeasible");
  EXPECT_STREQ(to_string(QpStatus::kMaxIterations), "max_iterations");
  EXPECT_STREQ(to_string(QpStatus::kNotConvex), "not_convex");
  EXPECT_STREQ(to_string(QpStatus::kInvalidInput), "invalid_input");
}

}  // namespace
}  // namespace craned::qp::testing
