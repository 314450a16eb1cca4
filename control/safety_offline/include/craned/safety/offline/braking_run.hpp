// Offline experiments on the NONLINEAR plant that the safe-distance models are
// learned from and judged against (paper Fig. 3a):
//   * accelerate_until(): from rest with a nominal controller until v >= v_k;
//   * run_braking(): brake with a braking controller from a state until rest,
//     measuring the payload's reach (how far its front edge really travels).
// Both step the controller once per period T with its command (a force, or
// the drive's speed setpoint: plant.params().drive) held over the period, on
// the plant with its drive (DrivenPlant), exactly as the real-time loop does.
//
// Library craned_safety_offline. Threads: offline tools and tests only (they allocate nothing per
// step, but a run takes many periods of computation).
#pragma once

#include <random>
#include <string>

#include "craned/controllers/controller.hpp"
#include "craned/model/plant.hpp"
#include "craned/safety/rest_criterion.hpp"
#include "craned/safety/safe_distance_model.hpp"
#include "craned/safety/state_predictor.hpp"

namespace craned::safety {

struct BrakingRunSettings {
  RestCriterion rest;
  /// Stop waiting after this long (the run is then reported as not at rest).
  double max_time_s = 30.0;
  /// Keep simulating this long after rest to catch a late payload excursion.
  double settle_s = 1.0;
  /// A run that never comes to rest (a braking controller that leaves the
  /// payload swinging, e.g. ua from a swinging state) still has a final
  /// reach if the payload's furthest position grew by at most
  /// settle_tolerance_m over the last settle_window_s of the run.
  double settle_window_s = 5.0;
  double settle_tolerance_m = 1.0e-4;
};

struct BrakingRun {
  VelocitySample sample;  ///< v, trolley distance, payload reach, stop time, max swing
  State final_state;
  bool reached_rest = false;
  /// reached_rest, or the reach stopped growing (see settle_window_s): the
  /// payload_reach_m is final.
  bool reach_settled = false;
  /// Largest speed against the initial direction of travel (sign of v at the
  /// decision, +x at v = 0), observed every 5 ms; 0 if it never reversed.
  double reversal_mps = 0.0;
  double max_abs_force_n = 0.0;
};

/// Starts `braking` at `t0_s` from `s0` and simulates until rest (+settle_s).
/// payload_reach_m = max over the run of (x + l sin theta) minus its initial
/// value, and, when the run ends at rest, at least x + l sin(A) at its end
/// minus that value (A = sqrt(theta^2 + (l/g) theta_dot^2), the amplitude
/// the payload goes on swinging with about the stopped trolley);
/// trolley_distance_m = x at rest minus x at the decision.
BrakingRun run_braking(Controller& braking, const NonlinearPlant& plant, const State& s0,
                       double t0_s, const BrakingRunSettings& settings);

struct AccelerationRun {
  State state;       ///< state at the first period with v >= v_target
  double t_s = 0.0;  ///< its time (from the start at rest)
  bool reached = false;
};

/// From `s0` at t = 0, steps `normal` (target `target_m`) until v >= v_target
/// or `max_time_s`. When the speed never gets there, `reached` is false and
/// `state` is the fastest state seen.
AccelerationRun accelerate_until(NominalController& normal, const NonlinearPlant& plant,
                                 const State& s0, double target_m, double v_target_mps,
                                 double max_time_s);

/// A random state uniform in the envelope box (x = 0; v, theta and
/// omega = sqrt(l/g) theta_dot each uniform), as the evaluation draws them.
State random_state_in(std::mt19937_64& rng, const StateEnvelope& envelope, double rope_length_m,
                      double gravity_mps2);

}  // namespace craned::safety
