// FastPositioningMpc ("fast"): moves the trolley to its target and brings the
// payload to rest there as early as the force, speed and swing limits allow
// (issue 17), from any state of the operating envelope (a new GOTO while
// moving and swinging), towards any distance, in either direction.
//
// Each period it solves QPs over the linearised ZOH model with input
// blocking (fine_moves single-period moves, then longer blocks; the horizon
// follows the crane's swing period, controllers_config.hpp), in the move
// frame (mirrored so that the target lies ahead, positions measured from the
// trolley):
//
//   minimise   -w_p sum_k x_k                       progress: distance to go
//              + r_u sum_j b_j u_j^2 + rho_theta s_theta + rho_x s_x
//   subject to |u_j| <= F_max                          every move
//              |theta_k| <= theta_max - margin + s_theta   k = 1..N (soft)
//              |v_k| <= cap                            k = 1..N (cap = max(v_max, |v|
//                                                      at the GOTO), hard)
//              L - s_x <= x_k <= U + s_x               k = 1..N (soft; U = the target:
//                                                      no overshoot; L, U: travel limits)
//              terminal set, by mode:
//     far:     v_N = theta_N = theta_dot_N = 0         (able to stop within the horizon)
//     arrive j: x = target, v = theta = theta_dot = 0  at every block end from the j-th on
//
// Far from the target the progress term drives the trolley at the limits
// (the plan always keeps a stop within the horizon). Once a plan reaches the
// target, the controller searches the earliest block end j at which the
// crane can be at rest at the target with every soft row satisfied (slacks
// zero): the shrinking-horizon minimum-time problem, whose feasibility is
// monotone in j. From then on each period tries the previous arrival and one
// block earlier (two QPs, warm-started from the active set of the last
// success); the earliest arrival that holds is applied. Requiring rest at
// every later block end keeps the receding horizon from postponing the last
// swing (the trap a sum of positions falls into, see braking_mpc.hpp).
// Within arrive_tolerance_m of the target with |v| < rest_velocity_mps and
// swing amplitude < rest_swing_rad it stops solving and holds (a gentle
// centre-of-mass position/velocity loop, time constant hold_time_s), reports
// at_rest, and re-engages if pushed out. If every solve fails it applies the
// next move of the last good plan and reports ok = false.
//
// Velocity mode (CraneParams::drive): the moves are the speed setpoint's
// lead w = u - v over the trolley speed (planning_model(): the drive gets u
// = v + w), |w| <= tau accel_limit, the input weight acts on (w / (tau
// accel_limit))^2, the hold is a position loop through the speed setpoint,
// and the horizon's stopping time uses the drive's acceleration.
//
// Threads: construction at start-up (builds and factorises the QP, checks
// that the horizon can stop the crane from v_max with the swing limit held,
// else throws std::invalid_argument); set_travel_limits at start-up (throws
// std::invalid_argument naming both values unless they are finite with
// x_min_m < x_max_m); set_target / start / step in the real-time cycle,
// allocation-free.
#pragma once

#include <Eigen/Core>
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

class FastPositioningMpc final : public NominalController {
 public:
  FastPositioningMpc(const CraneParams& crane, const FastPositioningConfig& config);
  ~FastPositioningMpc() override;

  const char* name() const override { return "fast"; }
  void start(const State& state, double t_s) override;
  double step(const State& state, double t_s) override;
  StepInfo last_step() const override { return info_; }
  CommandKind command_kind() const override { return kind_; }
  void set_target(double x_target_m) override;
  double target() const override { return target_m_; }
  void set_travel_limits(double x_min_m, double x_max_m) override;

  /// The horizon this crane gets (periods) and its blocking.
  static std::vector<int> block_lengths(const CraneParams& crane,
                                        const FastPositioningConfig& config);
  int horizon_steps() const { return horizon_; }
  int qp_variables() const;
  int qp_constraints() const;
  /// QPs solved in the last step (0 at rest).
  int last_solves() const { return solves_; }
  /// Predicted periods until rest at the target (0 when not known: far mode).
  int planned_arrival_steps() const { return arrival_ >= 0 ? ends_[arrival_] : 0; }

 private:
  enum class Mode { kFar, kArrive, kHold };
  /// Sets the limits that do not depend on the mode for a move-frame state.
  void load_frame(const State& frame_state, double distance_m, double lower_m, double upper_m);
  /// Terminal rows: far mode (arrival < 0) or rest at the target from block end `arrival` on.
  void load_terminal(int arrival, double distance_m);
  /// One solve; true when solved with every slack zero (the plan is kept).
  bool try_solve(int arrival, double distance_m);
  bool far_plan_reaches(double distance_m) const;

  CraneParams crane_;
  FastPositioningConfig config_;
  CommandKind kind_ = CommandKind::kForce;
  int horizon_ = 0;
  int moves_ = 0;
  std::vector<int> ends_;                         ///< step (1..N) at the end of each block
  Eigen::MatrixXd Px_, Pv_, Ptheta_, Pthetadot_;  ///< N x 4 free responses
  Eigen::VectorXd g_, g_far_, g_arrive_, lower_, upper_, a_lower_, a_upper_;
  Eigen::VectorXd px_, pv_, ptheta_, pthetadot_;
  Eigen::VectorXd psi_x_end_;                ///< x_N's response to the moves
  Eigen::VectorXd plan_;                     ///< last accepted solution
  Eigen::VectorXi bound_sides_, row_sides_;  ///< its active set (warm start of the next solves)
  bool have_warm_ = false;
  std::unique_ptr<qp::QpSolver> solver_;
  double target_m_ = 0.0;
  double x_min_m_ = -1e300, x_max_m_ = 1e300;
  double speed_cap_ = 0.0;
  double direction_ = 1.0;
  Mode mode_ = Mode::kFar;
  int arrival_ = -1;  ///< block index of the planned arrival (kArrive)
  int plan_age_ = 0;  ///< periods since plan_ was computed
  int solves_ = 0;
  StepInfo info_;
};

}  // namespace craned
