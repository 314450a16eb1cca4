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

namespace craned::safety {

struct BrakingRunSettings {
  RestCriterion rest;
  /// Stop waiting after this long (the run is then reported as not at rest).
  double max_time_s = 30.0;
  /// Keep simulating this long after rest to catch a late payload excursion.
  double settle_s = 1.0;
};

struct BrakingRun {
  VelocitySample sample;  ///< v, trolley distance, payload reach, stop time, max swing
  State final_state;
  bool reached_rest = false;
  double max_abs_force_n = 0.0;
};

/// Starts `braking` at `t0_s` from `s0` and simulates until rest (+settle_s).
/// payload_reach_m = max over the run of (x + l sin theta) minus its initial
/// value; trolley_distance_m = x at rest minus x at the decision.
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

/// A random state of the operating envelope (x = 0): v uniform in
/// [-v_max, v_max], the swing uniform over the disc of amplitude
/// sqrt(theta^2 + (l/g) theta_dot^2) <= amplitude_max_rad.
State random_envelope_state(std::mt19937_64& rng, const CraneParams& p, double amplitude_max_rad);

}  // namespace craned::safety
