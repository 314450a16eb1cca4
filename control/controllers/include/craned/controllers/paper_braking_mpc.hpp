// PaperBrakingMpc ("paper"): the braking MPC of the paper's section 3, as
// written, kept for comparison with BrakingMpc.
//
//   reference (12):  r(k) = y(t0) (1 - tanh(lambda k T)), k counted from the
//                    braking decision (start()), y = [theta, v, theta_dot];
//   cost (14)/(15):  (R - Y)' Q (R - Y) over Np steps, position unweighted,
//                    plus a small input weight (the paper has none, and its
//                    Hessian can be singular);
//   moves:           Nc free moves, moves after Nc are zero (eq. 10);
//   constraints:     (17) |u| <= u_max and (18)
//                    -M a_max - m g theta <= u <= M a_max - m g theta, with
//                    a_max = sqrt(l g)/T (theta_max - sqrt(theta^2 + l/g theta_dot^2))
//                    (paper-notes.md), on the FIRST move only.
//
// Velocity mode (a speed-controlled drive, CraneParams::drive): the moves
// are the speed setpoint's lead w = u - v over the trolley speed
// (planning_model(): zero moves after Nc hold the speed, as zero forces let
// the trolley coast), the input weight acts on the force (M + m) w / tau the
// initial acceleration w / tau stands for, (18) becomes |w_0| / tau <=
// min(a_max, accel_limit), and every move keeps |w| <= tau accel_limit.
//
// Weakness kept on purpose: nothing bounds the swing later in the horizon,
// so the swing limit is met only through the choice of lambda and Q.
// Reference alignment: the paper stacks r(k_i) .. r(k_i + Np - 1) against
// Y = y(k_i + 1) .. y(k_i + Np); we align r(k_i + j) with y(k_i + j).
//
// Threads: construction at start-up (builds and factorises the QP);
// start()/step() in the real-time cycle, allocation-free.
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

class PaperBrakingMpc final : public Controller {
 public:
  PaperBrakingMpc(const CraneParams& crane, const PaperBrakingMpcConfig& config);
  ~PaperBrakingMpc() override;

  const char* name() const override { return "paper"; }
  void start(const State& state, double t_s) override;
  double step(const State& state, double t_s) override;
  StepInfo last_step() const override { return info_; }
  CommandKind command_kind() const override { return kind_; }

  /// QP size: variables and general rows.
  int qp_variables() const;
  int qp_constraints() const;

 private:
  CraneParams crane_;
  PaperBrakingMpcConfig config_;
  CommandKind kind_ = CommandKind::kForce;
  double speed_cap_ = 0.0;   ///< velocity mode: max(v_max, |v| at start())
  Eigen::MatrixXd P_;        ///< 4 Np x 4 free response
  Eigen::MatrixXd G_;        ///< Nc x 4 Np: g = G (R - P s0)
  Eigen::VectorXd weights_;  ///< 4 Np diagonal of Q
  Eigen::VectorXd residual_, g_, lower_, upper_, a_lower_, a_upper_;
  std::unique_ptr<qp::QpSolver> solver_;
  State y0_ = State::Zero();
  double t0_s_ = 0.0;
  StepInfo info_;
};

}  // namespace craned
