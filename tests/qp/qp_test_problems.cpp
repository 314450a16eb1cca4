#include "qp_test_problems.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace craned::qp::testing {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double inf_norm(const Eigen::VectorXd& v) {
  return v.size() ? v.cwiseAbs().maxCoeff() : 0.0;
}

struct Side {
  double value, lower, upper, multiplier;
};

// Adds one constraint's contribution (value within [lower, upper], multiplier
// > 0 only at upper, < 0 only at lower) to the residuals.
void check_constraint(const Side& c, double multiplier_scale, Kkt& k) {
  const double value_scale = 1.0 + std::abs(c.value);
  k.primal =
      std::max({k.primal, (c.value - c.upper) / value_scale, (c.lower - c.value) / value_scale});
  const double mu = c.multiplier / multiplier_scale;
  if (mu > 0) {
    if (!std::isfinite(c.upper))
      k.dual_sign = std::max(k.dual_sign, mu);
    else
      k.complementarity = std::max(k.complementarity, mu * (c.upper - c.value) / value_scale);
  } else if (mu < 0) {
    if (!std::isfinite(c.lower))
      k.dual_sign = std::max(k.dual_sign, -mu);
    else
      k.complementarity = std::max(k.complementarity, -mu * (c.value - c.lower) / value_scale);
  }
}

}  // namespace

double Kkt::worst() const {
  return std::max({stationarity, primal, dual_sign, complementarity});
}

Kkt check_kkt(const Problem& p, const Eigen::VectorXd& x, const Eigen::VectorXd& w,
              const Eigen::VectorXd& z) {
  Kkt k;
  const Eigen::VectorXd hx = p.H * x;
  const Eigen::VectorXd atz = p.A.transpose() * z;
  const double scale = 1.0 + std::max({inf_norm(hx), inf_norm(p.g), inf_norm(atz), inf_norm(w)});
  k.stationarity = inf_norm(hx + p.g + atz + w) / scale;
  const Eigen::VectorXd ax = p.A * x;
  for (int j = 0; j < p.n(); ++j)
    check_constraint({x(j), p.x_lower(j), p.x_upper(j), w(j)}, scale, k);
  for (int i = 0; i < p.m(); ++i)
    check_constraint({ax(i), p.a_lower(i), p.a_upper(i), z(i)}, scale, k);
  return k;
}

Kkt check_kkt(const Problem& p, const QpSolver& solver) {
  return check_kkt(p, solver.x(), solver.bound_multipliers(), solver.constraint_multipliers());
}

Eigen::MatrixXd ProblemGenerator::normal_matrix(int rows, int cols) {
  Eigen::MatrixXd a(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) a(i, j) = normal();
  return a;
}

Eigen::MatrixXd ProblemGenerator::spd_matrix(int n) {
  const Eigen::MatrixXd b = normal_matrix(n, n);
  Eigen::MatrixXd h = b.transpose() * b / n + 0.05 * Eigen::MatrixXd::Identity(n, n);
  return 0.5 * (h + h.transpose());
}

Problem ProblemGenerator::feasible(int n, int m) {
  Problem p;
  p.H = spd_matrix(n);
  p.A = normal_matrix(m, n);
  Eigen::VectorXd x0(n);
  for (int j = 0; j < n; ++j) x0(j) = uniform(-1.0, 1.0);
  p.x_lower.resize(n);
  p.x_upper.resize(n);
  for (int j = 0; j < n; ++j) {
    const int kind = uniform_int(0, 3);  // 0 two-sided, 1 lower only, 2 upper only, 3 free
    p.x_lower(j) = (kind == 0 || kind == 1) ? x0(j) - uniform(0.0, 1.0) : -kInf;
    p.x_upper(j) = (kind == 0 || kind == 2) ? x0(j) + uniform(0.0, 1.0) : kInf;
  }
  const Eigen::VectorXd v = p.A * x0;
  p.a_lower.resize(m);
  p.a_upper.resize(m);
  int equalities = 0;
  for (int i = 0; i < m; ++i) {
    int kind = uniform_int(0, 4);  // 0-1 two-sided, 2 lower only, 3 upper only, 4 equality
    if (kind == 4 && equalities >= n / 4) kind = 0;
    if (kind == 4) {
      ++equalities;
      p.a_lower(i) = p.a_upper(i) = v(i);
      continue;
    }
    p.a_lower(i) = (kind <= 2) ? v(i) - uniform(0.0, 2.0) : -kInf;
    p.a_upper(i) = (kind <= 1 || kind == 3) ? v(i) + uniform(0.0, 2.0) : kInf;
  }
  Eigen::VectorXd target(n);
  for (int j = 0; j < n; ++j) target(j) = 3.0 * normal();
  p.g = -(p.H * target);
  p.x_feasible = x0;
  return p;
}

Problem ProblemGenerator::perturbed(const Problem& p, double size) {
  Problem q = p;
  for (int j = 0; j < q.n(); ++j) q.g(j) += size * normal();
  auto move = [&](double& lower, double& upper, double feasible_value) {
    if (lower == upper) return;
    if (std::isfinite(lower)) lower = std::min(lower + size * uniform(-1.0, 1.0), feasible_value);
    if (std::isfinite(upper)) upper = std::max(upper + size * uniform(-1.0, 1.0), feasible_value);
  };
  const Eigen::VectorXd v = p.A * p.x_feasible;
  for (int j = 0; j < q.n(); ++j) move(q.x_lower(j), q.x_upper(j), p.x_feasible(j));
  for (int i = 0; i < q.m(); ++i) move(q.a_lower(i), q.a_upper(i), v(i));
  return q;
}

QpStatus solve(QpSolver& solver, const Problem& p) {
  return solver.solve(p.g, p.x_lower, p.x_upper, p.a_lower, p.a_upper);
}

QpStatus setup_and_solve(QpSolver& solver, const Problem& p) {
  const QpStatus s = solver.setup(p.H, p.A);
  if (s != QpStatus::kSolved) return s;
  return solve(solver, p);
}

}  // namespace craned::qp::testing
