// PositioningMpc ("mpc"): the nominal MPC of the paper's section 5.1.1 that
// moves the trolley from rest to a target position and stops there.
//
// Reference (22)/(23), generated each period over the horizon from the
// current position:  r(0) = x,  r(j) = c_j r(j-1) + (1 - c_j) x_target,
// c_j = c0 exp(-beta (jT)^2), each step rate-limited to |r(j) - r(j-1)| <=
// v_max T (ours, not the paper's: without it the tracking cost grows with
// the distance to the target and beats the exact penalties below, so a far
// target broke the speed and swing limits); the velocity reference is its
// difference quotient. Cost: q_x (r - x)^2 + q_v (r_v - v)^2 + q_theta theta^2 +
// q_thetadot theta_dot^2 per predicted step, plus r u^2 per period.
// Constraints: |F| <= F_max (bounds), |theta_k| <= theta_max - margin and
// |v_k| <= v_max at every predicted step, soft with one heavily penalised
// slack each (exact penalty), so the QP is feasible under model mismatch.
// Nc moves, the last one held to the horizon end (predict()). A solve that
// stops at the iteration limit applies its first move with ok = false; a
// solve that fails otherwise applies 0 N (the trolley coasts; velocity mode:
// the setpoint holds the trolley speed) with ok = false.
// Velocity mode (CraneParams::drive): the moves are the speed setpoint's
// lead w = u - v over the trolley speed (planning_model()), |w| <= tau
// accel_limit, the input weight on the force (M + m) w / tau stands for.
//
// Threads: construction at start-up (builds and factorises the QP);
// set_target/start/step in the real-time cycle, allocation-free.
#pragma once

#include <Eigen/Core>
#include <memory>

#include "craned/controllers/controller.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/model/crane_params.hpp"

namespace craned::qp {
class QpSolver;
}

namespace craned {

class PositioningMpc final : public NominalController {
 public:
  PositioningMpc(const CraneParams& crane, const PositioningMpcConfig& config);
  ~PositioningMpc() override;

  const char* name() const override { return "mpc"; }
  void start(const State& state, double t_s) override;
  double step(const State& state, double t_s) override;
  StepInfo last_step() const override { return info_; }
  CommandKind command_kind() const override { return kind_; }
  void set_target(double x_target_m) override { target_m_ = x_target_m; }
  double target() const override { return target_m_; }

  int qp_variables() const;
  int qp_constraints() const;

 private:
  CraneParams crane_;
  PositioningMpcConfig config_;
  CommandKind kind_ = CommandKind::kForce;
  int horizon_ = 0;
  int moves_ = 0;
  Eigen::MatrixXd P_;            ///< 4 Np x 4
  Eigen::MatrixXd G_;            ///< Nc x 4 Np: gradient = G (R - P s0)
  Eigen::MatrixXd Ptheta_, Pv_;  ///< Np x 4
  Eigen::VectorXd soften_;       ///< c_j, j = 1..Np
  Eigen::VectorXd residual_, g_, lower_, upper_, a_lower_, a_upper_, ptheta_, pv_;
  std::unique_ptr<qp::QpSolver> solver_;
  double target_m_ = 0.0;
  StepInfo info_;
};

}  // namespace craned
