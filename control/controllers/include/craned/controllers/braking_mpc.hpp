// BrakingMpc ("optimal"): brakes the crane so that the payload stops as short
// as the drive and swing limits allow, from any state of the operating
// envelope (|v| <= v_max, swing amplitude <= 0.75 theta_max), on any crane
// (the horizon follows its swing period) and with either drive
// (CraneParams::drive: a force, or a speed setpoint for the drive's speed
// loop).
//
// Each period it solves one QP over the linearised ZOH model (linear_model.hpp)
// with input blocking (block_lengths, horizon = their sum), in the braking
// frame (states mirrored when braking from a negative velocity):
//
//   minimise   w_r r                                  r: the payload reach (epigraph)
//              + w_e sum_k E_k                        energy left: come to rest early
//              + r_u sum_j b_j e_j^2 + rho s          regularisation, exact swing penalty
//              (+ rho_v s_v                           speed_bound initial: speed slack)
//   subject to x_k + l theta_k <= r                    k = 1 .. N (reach from the current x)
//              |theta_k| <= theta_max - margin + s     k = 1 .. N-1, s >= 0 (soft)
//              0 <= v_k <= max(v_max, |v_0|)           k = 1 .. N-1 (no reversing, no
//                                                     speeding up past v_max; v_0 at
//                                                     the braking decision)
//              v_N = theta_N = theta_dot_N = 0         rest at the horizon end
//   force mode:    the moves are forces, |u_j| <= F_max, e_j = u_j (N)
//   velocity mode: the moves are the speed setpoint's lead over the trolley
//                  speed at each period's start, w_j = u - v (planning_model():
//                  the drive gets u = v + w), |w_j| <= tau accel_limit (the
//                  lag starts each period's acceleration at w / tau and lets
//                  it decay: every period keeps the drive's limit), e_j =
//                  (M + m) w_j / tau, the force the acceleration stands for
//   speed_bound initial: v_k - s_v <= c_k, s_v >= 0 (soft), c_k = |v_0| at
//                  the decision and then the controller's side of the
//                  monitored ramp (below).
//
// The weights w_e, r_u are configured for the paper's crane and scaled for
// any other (weight_scales()): unscaled, a 3 t crane's energy and force terms
// outweighed the reach and it stopped 6 % beyond the limit.
// The reach term is the LP of the physical limit (paper-notes.md) and
// dominates; the small energy term E_k = kinetic + potential (J) picks, among
// the plans of shortest reach, the one that comes to rest first. (A linear
// cost on the sum of payload positions instead rewards postponing the
// removal of the last swing, which a receding horizon then does forever.)
// The swing rows share one slack s with a heavy linear penalty (exact
// penalty): it stays 0 whenever the hard bound is feasible and keeps the QP
// feasible under model mismatch. Once at rest (|v| < rest_velocity_mps and
// swing amplitude < rest_swing_rad) it stops solving, holds (force mode: the
// centre-of-mass velocity damped to zero; velocity mode: setpoint 0) and
// reports at_rest; it re-engages if the state leaves rest. If a solve fails
// it applies the second move of the last solved plan and reports ok = false;
// while solves keep failing it repeats that same move (the plan is not
// shifted). At
// configuration and on reaching rest it solves once from a typical braking
// state, so that the step at a braking decision warm-starts near its
// solution.
//
// Horizon: block_lengths as configured, or (when empty) derived from the
// crane: N = ceil(1.25 (2 pi / omega + v_max / a_stop) / T) periods, a_stop =
// CraneParams::stopping_deceleration_mps2(), blocked into 5 single periods,
// then moves of 1/50 swing period (at least one period) up to 0.7 swing
// periods, then 15 growing blocks (growing_blocks()): the shortest reach is
// decided within the first swing period, where the plan needs its
// resolution (with the lab crane's 25 moves the speed-mode crane stopped
// 2.4-3.1 % beyond the limit from 0.05-0.1 m/s). Either must reach at least one
// swing period (issue 15: the rest at the horizon's end needs it), and from
// v_max at the edge of the
// envelope (8 swing phases) the plan must keep the swing bound without the
// slack; the constructor throws std::invalid_argument otherwise, and the
// configuration reader turns that into an error naming block_lengths.
//
// speed_bound initial (drive-side safe stop monitoring, IEC 61800-5-2 SS1 /
// SBR): at start() the decision's plan is solved with |v_k| <= |v_0|, and a
// monitored ramp is derived from it (monitored_ramp(): hold until t1, then
// linear to the tolerance at t_stop = the plan's stop + ramp_time_margin_s);
// every later step keeps v_k <= ramp(t_k) - ramp_speed_tolerance_mps. The
// published ramp therefore lies ramp_speed_tolerance_mps above what the
// controller allows itself, and it is what an external monitor checks.
//
// Threads: construction at start-up (builds and factorises the QP);
// start()/step()/monitored_ramp() in the real-time cycle, allocation-free.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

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
  /// The braking decision. With speed_bound initial it also plans (one QP)
  /// and fixes the monitored ramp.
  void start(const State& state, double t_s) override;
  double step(const State& state, double t_s) override;
  StepInfo last_step() const override { return info_; }
  CommandKind command_kind() const override { return kind_; }
  SpeedRamp speed_ramp() const override { return ramp_; }

  /// The effective blocking for this crane: config.block_lengths, or the
  /// derived one when that is empty.
  static std::vector<int> block_lengths(const CraneParams& crane, const BrakingMpcConfig& config);
  /// How the configured energy and input weights scale for this crane: they
  /// are the paper crane's (config/crane.yaml), and for another crane each
  /// term keeps its share of the cost against the reach term, energy by
  /// (E_ref / E) (R / R_ref), input by (F_ref / F)^2 (R / R_ref), with E the
  /// kinetic energy at v_max, R the stopping distance v_max^2 / (2 a_stop),
  /// F the drive's force (velocity mode: (M + m) accel_limit). Exactly 1
  /// for the paper's crane.
  struct WeightScales {
    double energy = 1.0;
    double input = 1.0;
  };
  static WeightScales weight_scales(const CraneParams& crane);
  /// The shortest horizon this crane admits: one swing period 2 pi / omega,
  /// in periods (rounded up); the envelope check comes on top.
  static int minimum_horizon_steps(const CraneParams& crane);

  int horizon_steps() const { return horizon_; }
  /// QP size: variables (moves, slacks, reach) and general rows.
  int qp_variables() const;
  int qp_constraints() const;
  /// The swing slack of the last solve, rad (0 when the swing rows hold).
  double last_swing_slack_rad() const { return slack_; }
  /// speed_bound initial: the speed slack of the last solve, m/s.
  double last_speed_slack_mps() const { return speed_slack_; }

 private:
  /// Fills the QP limits for a braking-frame state and solves. `elapsed_s`
  /// is the time since the decision (for the ramp rows).
  qp::QpStatus solve_from(const State& braking_frame_state, double elapsed_s);
  /// Solves once from a typical braking state to leave the solver warm.
  void prime();
  /// Derives the monitored ramp from the plan just solved from `s`.
  void derive_ramp(const State& braking_frame_state);
  /// Refuses a horizon that cannot stop the crane within the swing bound.
  void check_horizon();

  CraneParams crane_;
  BrakingMpcConfig config_;
  CommandKind kind_ = CommandKind::kForce;
  bool speed_rows_ = false;  ///< speed_bound initial: the soft speed rows exist
  int horizon_ = 0;
  int moves_ = 0;
  int is_ = 0, ir_ = 0, iv_ = -1;  ///< columns: swing slack, reach, speed slack
  int ramp_row_ = 0;               ///< first row of the ramp rows
  Eigen::MatrixXd Pv_, Ptheta_, Pthetadot_, Ppayload_;  ///< N x 4 free response rows
  Eigen::MatrixXd Psi_v_;                               ///< N x nu: v_k's response to the moves
  Eigen::MatrixXd state_gradient_;                      ///< nu x 4: energy cost gradient per state
  Eigen::VectorXd g_, lower_, upper_, a_lower_, a_upper_;
  Eigen::VectorXd pv_, ptheta_, pthetadot_, ppayload_;  ///< free responses at the state
  Eigen::VectorXd previous_;                            ///< last solution (fallback)
  std::unique_ptr<qp::QpSolver> solver_;
  double direction_ = 1.0;
  double speed_cap_ = 0.0;   ///< max(v_max, |v| at the braking decision), m/s
  double hold_speed_ = 0.0;  ///< speed_bound initial: |v| at the decision, m/s
  double t0_s_ = 0.0;
  bool ramp_active_ = false;  ///< the ramp rows follow ramp_ (after the decision's plan)
  double line_t1_s_ = 0.0, line_stop_s_ = 0.0;  ///< the controller's own ramp line
  SpeedRamp ramp_;
  bool at_rest_ = false;
  double slack_ = 0.0;
  double speed_slack_ = 0.0;
  StepInfo info_;
};

}  // namespace craned
