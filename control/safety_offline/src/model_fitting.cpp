#include "craned/safety/offline/model_fitting.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace craned::safety {

SafeDistanceModel fit_safe_distance_model(const std::vector<VelocitySample>& samples,
                                          PolynomialSpec spec) {
  check_velocity_samples(samples, spec);
  const int offset = spec.through_origin ? 1 : 0;
  const int unknowns = spec.degree + 1 - offset;
  const int n = static_cast<int>(samples.size());
  Eigen::MatrixXd V(n, unknowns);
  Eigen::VectorXd y(n);
  for (int r = 0; r < n; ++r) {
    const double v = samples[static_cast<std::size_t>(r)].v_mps;
    for (int c = 0; c < unknowns; ++c) V(r, c) = std::pow(v, c + offset);
    y(r) = samples[static_cast<std::size_t>(r)].payload_reach_m;
  }
  const Eigen::VectorXd a = V.householderQr().solve(y);
  std::vector<double> coefficients(a.data(), a.data() + a.size());

  // The fit without a margin first (a margin that covers anything), then the
  // margin that covers every sample.
  const SafeDistanceModel fit = SafeDistanceModel::from_parts(samples, spec, coefficients,
                                                              std::numeric_limits<double>::max());
  double margin = 0.0;
  for (const VelocitySample& s : samples)
    margin = std::max(margin, s.payload_reach_m - fit.fitted(s.v_mps));
  return SafeDistanceModel::from_parts(samples, spec, std::move(coefficients), margin);
}

StatePredictor learn_state_predictor(Controller& braking, const NonlinearPlant& plant,
                                     const StateGridSpec& spec, const BrakingRunSettings& run) {
  const CraneParams& p = plant.params();
  const std::size_t n =
      static_cast<std::size_t>(spec.v_nodes * spec.amplitude_nodes * spec.phase_nodes);
  std::vector<double> reach(n, 0.0), stop(n, 0.0);
  // The grid's layout and node states (checks the spec).
  const StatePredictor grid = StatePredictor::from_parts(
      p.v_max_mps, p.rope_length_m, p.gravity_mps2, spec, reach, stop, 0.0, 0.0, 0.0);
  for (int iv = 0; iv < spec.v_nodes; ++iv) {
    for (int ir = 0; ir < spec.amplitude_nodes; ++ir) {
      for (int iphi = 0; iphi < spec.phase_nodes; ++iphi) {
        if (ir == 0 && iphi > 0) {  // amplitude 0: every phase is the same state
          reach[grid.node_index(iv, 0, iphi)] = reach[grid.node_index(iv, 0, 0)];
          stop[grid.node_index(iv, 0, iphi)] = stop[grid.node_index(iv, 0, 0)];
          continue;
        }
        const BrakingRun r = run_braking(braking, plant, grid.node_state(iv, ir, iphi), 0.0, run);
        reach[grid.node_index(iv, ir, iphi)] = r.sample.payload_reach_m;
        stop[grid.node_index(iv, ir, iphi)] = r.sample.stop_time_s;
      }
    }
  }
  // Calibrate the margins on states that are not nodes.
  const StatePredictor nodes = StatePredictor::from_parts(
      p.v_max_mps, p.rope_length_m, p.gravity_mps2, spec, reach, stop, 0.0, 0.0, 0.0);
  std::mt19937_64 rng(spec.calibration_seed);
  double worst_reach = 0.0, worst_stop = 0.0;
  for (int i = 0; i < spec.calibration_states; ++i) {
    const State s = random_envelope_state(rng, p, spec.amplitude_max_rad);
    const BrakingRun r = run_braking(braking, plant, s, 0.0, run);
    const StatePrediction guess = nodes.interpolate(s[kV], s[kTheta], s[kThetaDot]);
    worst_reach = std::max(worst_reach, r.sample.payload_reach_m - std::max(0.0, guess.reach_m));
    worst_stop = std::max(worst_stop, r.sample.stop_time_s - std::max(0.0, guess.stop_time_s));
  }
  return StatePredictor::from_parts(
      p.v_max_mps, p.rope_length_m, p.gravity_mps2, spec, std::move(reach), std::move(stop),
      worst_reach + spec.margin_extra_m, worst_stop + spec.stop_time_extra_s, worst_reach);
}

}  // namespace craned::safety
