// BrakingMpc ("optimal"): brakes the crane so that the payload stops as short
// as the force and swing limits allow, from any state of the operating
// envelope (|v| <= v_max, swing amplitude <= 0.75 theta_max).
//
// Each period it solves one QP over the linearised ZOH model (linear_model.hpp)
// with input blocking (block_lengths, horizon = their sum), in the braking
// frame (states mirrored when braking from a negative velocity):
//
//   minimise   w_r r                                  r: the payload reach (epigraph)
//              + w_e sum_k E_k                        energy left: come to rest early
//              + r_u sum_j b_j u_j^2 + rho s          regularisation, exact swing penalty
//   subject to x_k + l theta_k <= r                    k = 1 .. N (reach from the current x)
//              |u_j| <= F_max                          every move
//              |theta_k| <= theta_max - margin + s     k = 1 .. N-1, s >= 0 (soft)
//              0 <= v_k <= max(v_max, |v_0|)           k = 1 .. N-1 (no reversing, no
//                                                     speeding up past v_max; v_0 at
//                                                     the braking decision)
//              v_N = theta_N = theta_dot_N = 0         rest at the horizon end
//
// The reach term is the LP of the physical limit (paper-notes.md) and
// dominates; the small energy term E_k = kinetic + potential (J) picks, among
// the plans of shortest reach, the one that comes to rest first. (A linear
// cost on the sum of payload positions instead rewards postponing the
// removal of the last swing, which a receding horizon then does forever.)
// The swing rows share one slack s with a heavy linear penalty (exact
// penalty): it stays 0 whenever the hard bound is feasible and keeps the QP
// feasible under model mismatch. Once at rest (|v| < rest_velocity_mps and
// swing amplitude < rest_swing_rad) it stops solving, holds the centre-of-mass
// velocity at zero (a small damping force) and reports at_rest; it
// re-engages if the state leaves rest. If a solve fails it applies the second
// move of the last solved plan and reports ok = false; while solves keep
// failing it repeats that same move (the plan is not shifted). At
// configuration and on reaching
// rest it solves once from a typical braking state, so that the step at a
// braking decision warm-starts near its solution.
//
// Threads: construction at start-up (builds and factorises the QP);
// start()/step() in the real-time cycle, allocation-free.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "craned/controllers/controller.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/model/crane_params.hpp"

namespace craned::qp {
class QpSolver;
enum class QpStatus : std::uint8_t;
}  // namespace craned::qp

namespace craned {

class BrakingMpc final : public Controller {
 public:
  BrakingMpc(const CraneParams& crane, const BrakingMpcConfig& config);
  ~BrakingMpc() override;

  const char* name() const override { return "optimal"; }
  void start(const State& state, double t_s) override;
  double step(const State& state, double t_s) override;
  StepInfo last_step() const override { return info_; }

  int horizon_steps() const { return horizon_; }
  /// QP size: variables (moves, slack, reach) and general rows.
  int qp_variables() const;
  int qp_constraints() const;
  /// The swing slack of the last solve, rad (0 when the swing rows hold).
  double last_swing_slack_rad() const { return slack_; }

 private:
  /// Fills the QP limits for a braking-frame state and solves.
  qp::QpStatus solve_from(const State& braking_frame_state);
  /// Solves once from a typical braking state to leave the solver warm.
  void prime();

  CraneParams crane_;
  BrakingMpcConfig config_;
  int horizon_ = 0;
  int moves_ = 0;
  Eigen::MatrixXd Pv_, Ptheta_, Pthetadot_, Ppayload_;  ///< N x 4 free response rows
  Eigen::MatrixXd energy_gradient_;                     ///< nu x 4: energy cost gradient per state
  Eigen::VectorXd g_, lower_, upper_, a_lower_, a_upper_;
  Eigen::VectorXd pv_, ptheta_, pthetadot_, ppayload_;  ///< free response at the current state
  Eigen::VectorXd previous_;                            ///< last solution (fallback)
  std::unique_ptr<qp::QpSolver> solver_;
  double direction_ = 1.0;
  double speed_cap_ = 0.0;  ///< max(v_max, |v| at the braking decision), m/s
  bool at_rest_ = false;
  double slack_ = 0.0;
  StepInfo info_;
};

}  // namespace craned
