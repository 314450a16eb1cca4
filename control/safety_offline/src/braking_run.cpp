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
  run.sample.theta_rad = s0[kTheta];
  run.sample.theta_dot_radps = s0[kThetaDot];
  const double front0 = plant.payload_position(s0);
  double front_max = front0;
  double swing_max = std::abs(s0[kTheta]);
  double rest_since = -1.0;  // elapsed time at which rest began, < 0: moving
  const double direction = s0[kV] < 0.0 ? -1.0 : 1.0;
  const int max_steps = static_cast<int>(std::ceil(settings.max_time_s / T));
  // The furthest payload position when the settle window began.
  const int window_start = max_steps - static_cast<int>(std::ceil(settings.settle_window_s / T));
  double front_max_at_window = front0;
  State s = s0;
  DrivenPlant driven(p, s0);  // the crane with its drive (force or speed setpoint)
  braking.start(s, t0_s);
  int k = 0;
  for (; k < max_steps; ++k) {
    const double elapsed = k * T;
    if (k == window_start) front_max_at_window = front_max;
    if (rest_since >= 0.0 ? settings.rest.still_at_rest(p, s) : settings.rest.at_rest(p, s)) {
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
      run.reversal_mps = std::max(run.reversal_mps, -direction * s[kV]);
    }
  }
  run.reached_rest = rest_since >= 0.0;
  if (run.reached_rest) {
    // The run stops at rest, the payload does not: it keeps swinging about
    // the (held) trolley with its amplitude at rest, up to 1.5 mrad (still_at_rest),
    // l x 1.5 mrad = 2.4 mm on a 1.6 m rope, more than the settle time may
    // have shown. Its furthest point from here on is at most x + l sin(A).
    const double amplitude =
        std::min(std::hypot(s[kTheta], std::sqrt(p.rope_length_m / p.gravity_mps2) * s[kThetaDot]),
                 M_PI / 2.0);
    front_max = std::max(front_max, s[kX] + p.rope_length_m * std::sin(amplitude));
  }
  run.reach_settled =
      run.reached_rest || (k >= max_steps && window_start > 0 &&
                           front_max - front_max_at_window <= settings.settle_tolerance_m);
  run.final_state = s;
  run.sample.trolley_distance_m = s[kX] - s0[kX];
  run.sample.payload_reach_m = front_max - front0;
  run.sample.stop_time_s = run.reached_rest ? rest_since : settings.max_time_s;
  run.sample.max_swing_rad = swing_max;
  run.sample.reversal_mps = run.reversal_mps;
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

}  // namespace craned::safety
