// Fitting the safe-distance models offline, on the NONLINEAR plant:
//   * fit_safe_distance_model(): the paper's polynomial x_d(v) by least
//     squares on braking samples (section 4.1), made conservative by a margin;
//   * learn_state_predictor(): the never-short state predictor x_d(v, theta,
//     theta_dot): braking runs on a check lattice, cell margins, refinement.
// The models they return are the real-time library's (craned_safety:
// safe_distance_model.hpp, state_predictor.hpp), whose predict() runs in the
// cycle.
//
// Library craned_safety_offline. Threads: offline tools and tests only.
#pragma once

#include <functional>
#include <memory>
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

/// What learn_state_predictor() measured (crane-learn prints it).
struct StateLearnReport {
  int lattice_runs = 0;
  int refined_cells = 0;
  int refinement_blocks = 0;  ///< all levels
  int refinement_runs = 0;
  double largest_reach_margin_m = 0.0;
  double median_reach_margin_m = 0.0;
  double largest_lattice_error_m = 0.0;  ///< largest (actual - interpolated) on the lattice
  double largest_stop_margin_s = 0.0;
  double largest_swing_rad = 0.0;
  double seconds = 0.0;
};

using BrakingFactory = std::function<std::unique_ptr<Controller>()>;

/// The never-short state predictor (state_predictor.hpp, docs/safe-distance.md):
/// runs the braking controller (a fresh one from `make_braking` per block
/// of runs, so the result does not depend on `jobs`) from every point of
/// the check lattice and of the refinement levels, on the nonlinear plant,
/// in `jobs` threads, and derives the node values and the cell margins.
/// Throws std::invalid_argument for a bad spec or envelope, and
/// std::runtime_error naming the state when a run neither comes to rest nor
/// settles its reach within run.max_time_s (the controller cannot stop from
/// part of this envelope: learn a smaller one).
StatePredictor learn_state_predictor(const BrakingFactory& make_braking, const CraneParams& crane,
                                     const StateEnvelope& envelope, const StateGridSpec& spec,
                                     const BrakingRunSettings& run, int jobs = 1,
                                     StateLearnReport* report = nullptr);

}  // namespace craned::safety
