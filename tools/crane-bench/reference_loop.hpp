// The reference benchmark problem of crane-bench: the paper's crane
// (CraneParams defaults) discretised by zero-order hold, a condensed MPC with
// Nc = Np = 40, cost sum_k (100 v_k^2 + 1000 theta_k^2 + 10 theta_dot_k^2)
// + 0.01 sum_j u_j^2, |u_j| <= 10 N as bounds and |theta_k| <= 0.02 rad as 40
// general rows scaled to unit norm, run in closed loop on the linear model
// from [0, 0.3, 0.01, 0]. Each step() times the solve call alone.
//
// Baselines in the same process (step(&baselines)): the same problem solved
// again by a second solver without warm start (cold), and without any
// constraint (x = -H^-1 g by the Cholesky factor of H, the cost floor of any
// QP method), each timed around its solve call only.
//
// Threads: a benchmark tool; single-threaded.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "craned/model/linear_model.hpp"
#include "craned/qp/qp_solver.hpp"

namespace craned::bench {

struct SolveSample {
  qp::QpStatus status = qp::QpStatus::kInvalidInput;
  double solve_us = 0;   ///< steady_clock time around QpSolver::solve
  double violation = 0;  ///< largest constraint violation (rows as scaled), >= 0
  int iterations = 0;
};

/// The baselines of one step, on the same problem as its warm solve.
struct BaselineSample {
  qp::QpStatus cold_status = qp::QpStatus::kInvalidInput;
  double cold_us = 0;  ///< a solver without warm start
  int cold_iterations = 0;
  double cold_difference = 0;   ///< max |x_cold - x_warm|
  double unconstrained_us = 0;  ///< Cholesky solve of H x = -g
};

class ReferenceLoop {
 public:
  static constexpr int kHorizon = 40;  ///< Np = Nc
  static constexpr int kStepsPerEpisode = 100;
  static constexpr int kEpisodes = 20;

  ReferenceLoop();

  /// Back to the initial state [0, 0.3, 0.01, 0] (the solver stays warm).
  void start_episode();
  /// Solves the MPC for the current state, then applies u_0 to the linear
  /// model. With `baselines`, also solves the same problem cold and without
  /// constraints (after the warm solve; the state update uses the warm one).
  SolveSample step(BaselineSample* baselines = nullptr);
  const State& state() const { return state_; }

 private:
  void load_state_dependent_terms();
  double violation() const;

  LinearModel model_;
  Eigen::MatrixXd gradient_of_state_;  ///< g = gradient_of_state_ * s0
  Eigen::MatrixXd theta_of_state_;  ///< scaled theta rows: row_k(U) = theta_of_state_ * s0 + A_k U
  Eigen::MatrixXd A_;               ///< scaled theta rows
  Eigen::VectorXd row_scale_;       ///< 1 / |Psi_theta_k|
  qp::QpSolver solver_;
  qp::QpSolver cold_solver_;
  Eigen::LLT<Eigen::MatrixXd> hessian_llt_;
  Eigen::VectorXd x_free_;
  State state_;
  Eigen::VectorXd g_, u_lower_, u_upper_, row_lower_, row_upper_, row_value_;
};

}  // namespace craned::bench
