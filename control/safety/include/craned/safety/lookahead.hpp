// The danger zone's one-period look-ahead (issue 17: the zone accounts for
// the higher speeds the crane reaches sooner).
//
// The cycle decides at t_k whether to brake. Not braking commits the trolley
// to this period's force F_k, held over the period (|F_k| <= F_max); the
// next chance to brake is t_k + T, from the state s_{k+1}. The zone of eq.
// (21) predicts the reach from the measured state s_k and adds the travel
// v_k T of the period (the latency term). While the trolley accelerates
// towards the obstacle, braking from s_{k+1} reaches further than that.
//
// The look-ahead bounds where the payload gets to if braking starts at the
// next cycle instead. In the side's frame (the direction towards the side
// is +x, positions from the trolley at t_k):
//
//   front(F) = shift(F) + x_d(s_{k+1}(F)),
//   shift(F) = x_{k+1}(F) - v_k T + l (sin theta_{k+1}(F) - sin theta_k)
//
// with s_{k+1}(F) = A s_k + B F, the exact zero-order-hold discretisation of
// the linearised plant over one period, and x_d the learned reach. In
// velocity mode (crane.drive.mode: velocity) A, B and the bound are
// planning_model's and planning_input_limit's (linear_model.hpp): the input
// is the speed setpoint's lead w, |w| <= tau accel_limit, which the drive's
// acceleration limit enforces whatever the controller commands; "F" below
// reads "w" there. s_{k+1}
// is linear in F, so over |F| <= F_max it runs along a segment whose
// bounding box (v, theta, theta_dot) reachable() returns; shift is monotone
// in F (sin is, over the swing range), so its largest value is at one end.
// The zone takes
//
//   x_d = max(x_d(s_k), max shift + StatePredictor::bound_over_box(box)),
//
// an upper bound of front(F) for every force the nominal controller (or a
// faulty one, clamped to F_max) may hold this period: braking at the next
// cycle still ends with the payload inside the zone that made this cycle
// not brake. What remains is the linear model's error over one period on the
// nonlinear plant, which tests/safety/lookahead_test.cpp measures
// (Lookahead*.BrakingOnePeriodLaterEndsInsideTheZoneOfThisPeriod), with the
// shortfall of x_d(s_k) alone while the trolley accelerates.
//
// Threads: construction at start-up; reachable() is arithmetic on
// 4-vectors, allocation-free, called in the real-time cycle.
#pragma once

#include <array>

#include "craned/model/crane_params.hpp"
#include "craned/model/linear_model.hpp"
#include "craned/model/state.hpp"

namespace craned::safety {

/// The states one period ahead, for any force |F| <= F_max held over it.
struct ReachableBox {
  std::array<double, 3> lo{};  ///< v (m/s), theta (rad), theta_dot (rad/s)
  std::array<double, 3> hi{};
  double shift_max_m = 0.0;  ///< the largest shift(F) (see above)
};

class OnePeriodLookahead {
 public:
  explicit OnePeriodLookahead(const CraneParams& crane);

  /// RT. From the side-frame state (v, theta, theta_dot) at t_k.
  ReachableBox reachable(double v_mps, double theta_rad, double theta_dot_radps) const;

 private:
  LinearModel model_;
  double period_s_;
  double rope_length_m_;
  double input_limit_;  // planning_input_limit: F_max, or tau accel_limit in velocity mode
};

}  // namespace craned::safety
