// The nonlinear trolley-pendulum plant of the paper, eqs. (1)-(4), integrated
// with fixed-step RK4. Used by the simulators and every closed-loop test: all
// controllers are judged on this plant, not on their own linear model.
#pragma once

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

class NonlinearPlant {
 public:
  /// Longest RK4 substep, s.
  static constexpr double kMaxSubstep_s = 1e-3;

  explicit NonlinearPlant(const CraneParams& params) : p_(params) {}

  /// d/dt [x, v, theta, theta_dot] for trolley force `force_n`, eqs. (3)-(4).
  State derivative(const State& s, double force_n) const;
  /// Trolley acceleration, eq. (3), m/s^2.
  double trolley_acceleration(const State& s, double force_n) const;
  /// Advances `s` by `duration_s` with the force held, in RK4 substeps of at
  /// most kMaxSubstep_s. Allocation-free.
  State step(const State& s, double force_n, double duration_s) const;

  /// Total mechanical energy (J), potential measured from the payload at rest.
  double energy(const State& s) const;
  /// Horizontal momentum of trolley and payload (kg m/s).
  double momentum(const State& s) const;
  /// Horizontal payload position x + l sin(theta), m.
  double payload_position(const State& s) const;

  const CraneParams& params() const { return p_; }

 private:
  CraneParams p_;
};

}  // namespace craned
