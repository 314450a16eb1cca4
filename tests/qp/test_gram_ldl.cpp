// The recursively updated LDL' factorisation against direct solves.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <vector>

#include "craned/qp/detail/gram_ldl.hpp"
#include "qp_test_problems.hpp"

namespace craned::qp::testing {
namespace {

TEST(GramLdl, AppendAndRemoveMatchADirectFactorisation) {
  ProblemGenerator gen(17);
  const int n = 12;
  const Eigen::MatrixXd rows = gen.normal_matrix(30, n);
  const Eigen::MatrixXd gram = rows * rows.transpose();
  detail::GramLdl ldl(n);
  std::vector<int> members;
  Eigen::VectorXd cross(n), b(n);
  for (int step = 0; step < 200; ++step) {
    const bool add =
        members.empty() || (static_cast<int>(members.size()) < n && gen.uniform_int(0, 2) > 0);
    if (add) {
      const int j = gen.uniform_int(0, 29);
      bool present = false;
      for (int i : members) present = present || i == j;
      if (present) continue;
      for (std::size_t k = 0; k < members.size(); ++k)
        cross(static_cast<Eigen::Index>(k)) = gram(members[k], j);
      ASSERT_GT(ldl.stage(cross, gram(j, j)), 0.0);
      ldl.append_staged();
      members.push_back(j);
    } else {
      const int pos = gen.uniform_int(0, static_cast<int>(members.size()) - 1);
      ldl.remove(pos);
      members.erase(members.begin() + pos);
    }
    const int w = static_cast<int>(members.size());
    ASSERT_EQ(ldl.size(), w);
    Eigen::MatrixXd g_ww(w, w);
    for (int r = 0; r < w; ++r)
      for (int c = 0; c < w; ++c)
        g_ww(r, c) =
            gram(members[static_cast<std::size_t>(r)], members[static_cast<std::size_t>(c)]);
    const Eigen::VectorXd rhs = gen.normal_matrix(w, 1);
    b.head(w) = rhs;
    ldl.solve_in_place(b);
    const Eigen::VectorXd direct = g_ww.llt().solve(rhs);
    EXPECT_LE((b.head(w) - direct).norm(), 1e-9 * (1.0 + direct.norm())) << "step " << step;
  }
}

TEST(GramLdl, DependentRowHasZeroSchurComplementAndItsCombination) {
  Eigen::MatrixXd rows(3, 3);
  rows << 1, 0, 0, 0, 1, 0, 2, -3, 0;  // row 2 = 2 row 0 - 3 row 1
  const Eigen::MatrixXd gram = rows * rows.transpose();
  detail::GramLdl ldl(3);
  Eigen::VectorXd cross(3);
  ldl.stage(cross, gram(0, 0));
  ldl.append_staged();
  cross(0) = gram(0, 1);
  ldl.stage(cross, gram(1, 1));
  ldl.append_staged();
  cross << gram(0, 2), gram(1, 2), 0;
  EXPECT_NEAR(ldl.stage(cross, gram(2, 2)), 0.0, 1e-12);
  Eigen::VectorXd coefficients(3);
  ldl.staged_coefficients(coefficients);
  EXPECT_NEAR(coefficients(0), 2.0, 1e-12);
  EXPECT_NEAR(coefficients(1), -3.0, 1e-12);
}

}  // namespace
}  // namespace craned::qp::testing
