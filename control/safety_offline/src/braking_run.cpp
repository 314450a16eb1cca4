#include "craned/safety/offline/braking_run.hpp"

#include <algorithm>
#include <cmath>

namespace craned::safety {
namespace {
// Reach and swing are observed this many times per period (5 ms at T = 50 ms).
constexpr int kObservationsPerPeriod = 10;
}  // namespace

BrakingRun run_braking(Controller& braking, const NonlinearPlant& plant, const State& s0,
                       double t0_s, const BrakingRunSettings& settings) {
  const CraneParams& p = plant.params();
  const double T = p.period_s;
  BrakingRun run;
  run.sample.v_mps = s0[kV];
  const double front0 = plant.payload_position(s0);
  double front_max = front0;
  double swing_max = std::abs(s0[kTheta]);
  double rest_since = -1.0;  // elapsed time at which rest began, < 0: moving
  State s = s0;
  DrivenPlant driven(p, s0);  // the crane with its drive (force or speed setpoint)
  braking.start(s, t0_s);
  const int max_steps = static_cast<int>(std::ceil(settings.max_time_s / T));
  for (int k = 0; k < max_steps; ++k) {
    const double elapsed = k * T;
    if (settings.rest.at_rest(p, s)) {
      if (rest_since < 0.0) rest_since = elapsed;
      if (elapsed - rest_since >= settings.settle_s) break;
    } else {
      rest_since = -1.0;
    }
    const double command = braking.step(s, t0_s + elapsed);
    for (int j = 0; j < kObservationsPerPeriod; ++j) {  // the peaks between periods too
      driven.advance(command, T / kObservationsPerPeriod);
      s = driven.state();
      run.max_abs_force_n = std::max(run.max_abs_force_n, std::abs(driven.force_n()));
      front_max = std::max(front_max, plant.payload_position(s));
      swing_max = std::max(swing_max, std::abs(s[kTheta]));
    }
  }
  run.reached_rest = rest_since >= 0.0;
  run.final_state = s;
  run.sample.trolley_distance_m = s[kX] - s0[kX];
  run.sample.payload_reach_m = front_max - front0;
  run.sample.stop_time_s = run.reached_rest ? rest_since : settings.max_time_s;
  run.sample.max_swing_rad = swing_max;
  return run;
}

AccelerationRun accelerate_until(NominalController& normal, const NonlinearPlant& plant,
                                 const State& s0, double target_m, double v_target_mps,
                                 double max_time_s) {
  const double T = plant.params().period_s;
  AccelerationRun best;
  best.state = s0;
  State s = s0;
  DrivenPlant driven(plant.params(), s0);
  normal.set_target(target_m);
  normal.start(s, 0.0);
  const int max_steps = static_cast<int>(std::ceil(max_time_s / T));
  for (int k = 0; k <= max_steps; ++k) {
    const double t = k * T;
    if (s[kV] >= v_target_mps) return {s, t, true};
    if (s[kV] > best.state[kV]) {
      best.state = s;
      best.t_s = t;
    }
    driven.advance(normal.step(s, t), T);
    s = driven.state();
  }
  return best;
}

State random_envelope_state(std::mt19937_64& rng, const CraneParams& p, double amplitude_max_rad) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double v = (2.0 * unit(rng) - 1.0) * p.v_max_mps;
  const double r = amplitude_max_rad * std::sqrt(unit(rng));  // uniform over the disc
  const double phi = 2.0 * M_PI * unit(rng);
  const double sqrt_l_over_g = std::sqrt(p.rope_length_m / p.gravity_mps2);
  return make_state(0.0, v, r * std::cos(phi), r * std::sin(phi) / sqrt_l_over_g);
}

}  // namespace craned::safety
