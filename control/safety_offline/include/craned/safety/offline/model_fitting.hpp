// Fitting the safe-distance models offline, on the NONLINEAR plant:
//   * fit_safe_distance_model(): the paper's polynomial x_d(v) by least
//     squares on braking samples (section 4.1), made conservative by a margin;
//   * learn_state_predictor(): the state-aware grid x_d(v, theta, theta_dot),
//     braking runs from every node plus a calibration set for its margins.
// The models they return are the real-time library's (craned_safety:
// safe_distance_model.hpp, state_predictor.hpp), whose predict() runs in the
// cycle.
//
// Library craned_safety_offline. Threads: offline tools and tests only.
#pragma once

#include <vector>

#include "craned/controllers/controller.hpp"
#include "craned/model/plant.hpp"
#include "craned/safety/offline/braking_run.hpp"
#include "craned/safety/safe_distance_model.hpp"
#include "craned/safety/state_predictor.hpp"

namespace craned::safety {

/// Least squares (Householder QR) on the samples' payload reach, then the
/// margin max(sample - fit, 0). Throws std::invalid_argument when there are
/// fewer samples than coefficients or a speed is negative or repeated.
SafeDistanceModel fit_safe_distance_model(const std::vector<VelocitySample>& samples,
                                          PolynomialSpec spec);

/// Runs the grid and the calibration set (nv * (1 + (nr-1) * nphi) +
/// calibration_states braking runs). `braking` is restarted for each run.
StatePredictor learn_state_predictor(Controller& braking, const NonlinearPlant& plant,
                                     const StateGridSpec& spec, const BrakingRunSettings& run);

}  // namespace craned::safety
