// solve() allocates nothing, on every path: solved, warm and cold,
// infeasible, iteration cap, invalid input.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <vector>

#include "alloc_counter.hpp"
#include "qp_test_problems.hpp"

namespace craned::qp::testing {
namespace {

TEST(QpAllocation, SolveAllocatesNothing) {
  ProblemGenerator gen(23);
  const int n = 40, m = 50;
  const Problem base = gen.feasible(n, m);
  std::vector<Problem> sequence;
  for (int k = 0; k < 200; ++k)
    sequence.push_back(gen.perturbed(k == 0 ? base : sequence.back(), 0.1));
  Problem infeasible = base;
  infeasible.x_lower.setConstant(-1.0);
  infeasible.x_upper.setConstant(1.0);
  infeasible.a_lower(0) = infeasible.A.row(0).cwiseAbs().sum() + 1.0;
  infeasible.a_upper(0) = std::numeric_limits<double>::infinity();
  // Ill-conditioned (1e8), so that the final refinement step runs too.
  Problem stiff = gen.feasible(n, m);
  Eigen::VectorXd eigenvalues(n);
  for (int j = 0; j < n; ++j) eigenvalues(j) = std::pow(10.0, -4.0 + 8.0 * j / (n - 1));
  const Eigen::MatrixXd q = gen.normal_matrix(n, n).householderQr().householderQ();
  stiff.H = q * eigenvalues.asDiagonal() * q.transpose();
  stiff.H = 0.5 * (stiff.H + stiff.H.transpose()).eval();
  QpSolver stiff_solver(n, m);
  ASSERT_EQ(stiff_solver.setup(stiff.H, stiff.A), QpStatus::kSolved);
  Problem invalid = base;
  invalid.g(0) = std::numeric_limits<double>::quiet_NaN();

  QpSolver warm(n, m);
  QpSettings cold_settings;
  cold_settings.warm_start = false;
  QpSolver cold(n, m, cold_settings);
  QpSettings capped_settings;
  capped_settings.max_iterations = 2;
  QpSolver capped(n, m, capped_settings);
  ASSERT_EQ(warm.setup(base.H, base.A), QpStatus::kSolved);
  ASSERT_EQ(cold.setup(base.H, base.A), QpStatus::kSolved);
  ASSERT_EQ(capped.setup(base.H, base.A), QpStatus::kSolved);

  int solved = 0;
  std::size_t allocations = 0;
  {
    craned::testing::AllocationScope scope;
    for (const Problem& p : sequence) {
      solved += solve(warm, p) == QpStatus::kSolved;
      solved += solve(cold, p) == QpStatus::kSolved;
    }
    const bool failures_reported = solve(warm, infeasible) == QpStatus::kInfeasible &&
                                   solve(capped, base) == QpStatus::kMaxIterations &&
                                   solve(warm, invalid) == QpStatus::kInvalidInput;
    solved += solve(stiff_solver, stiff) == QpStatus::kSolved;
    allocations = scope.count();
    EXPECT_TRUE(failures_reported);
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(solved, 401);
}

}  // namespace
}  // namespace craned::qp::testing
