#include "craned/controllers/braking_sim.hpp"

#include <algorithm>
#include <cmath>

#include "craned/model/plant.hpp"

namespace craned {
namespace {
double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}
}  // namespace

BrakingResult simulate_braking(const CraneParams& crane, Controller& controller,
                               const State& initial, const BrakingSimOptions& options) {
  DrivenPlant driven(crane);
  const NonlinearPlant& plant = driven.plant();
  const double T = crane.period_s;
  const int periods = static_cast<int>(std::ceil(options.duration_s / T - 1e-9));
  const int substeps = static_cast<int>(std::ceil(T / NonlinearPlant::kMaxSubstep_s - 1e-9));
  const double h = T / substeps;
  // Work in the braking direction: mirror when braking from v0 < 0.
  const double dir = initial[kV] < 0.0 ? -1.0 : 1.0;

  BrakingResult r;
  std::vector<double> times_us;
  times_us.reserve(static_cast<std::size_t>(periods));
  if (options.record_trajectory) r.trajectory.reserve(static_cast<std::size_t>(periods) + 1);

  State s = initial;
  s[kX] = 0.0;
  driven.reset(s);
  controller.start(s, 0.0);
  r.ramp = controller.speed_ramp();
  r.ramp_excess_mps = r.ramp.valid ? -1e300 : 0.0;
  double last_moving_t = 0.0;  // the end of the last period in which |v| exceeded the threshold
  bool ever_moving = std::abs(s[kV]) > options.stop_velocity_mps;
  std::vector<double> theta_after;  // (t, |theta|) pairs to evaluate the residual swing
  std::vector<double> t_after;
  theta_after.reserve(static_cast<std::size_t>(periods * substeps) + 1);
  t_after.reserve(static_cast<std::size_t>(periods * substeps) + 1);
  const auto observe = [&](const State& y, double t) {
    if (r.ramp.valid) {
      r.ramp_excess_mps = std::max(r.ramp_excess_mps, std::abs(y[kV]) - r.ramp.limit_mps(t));
    }
    r.payload_reach_m = std::max(r.payload_reach_m, dir * plant.payload_position(y));
    r.max_swing_rad = std::max(r.max_swing_rad, std::abs(y[kTheta]));
    r.max_speed_mps = std::max(r.max_speed_mps, std::abs(y[kV]));
    if (std::abs(y[kV]) > options.stop_velocity_mps) {
      last_moving_t = t;
      ever_moving = true;
    }
    t_after.push_back(t);
    theta_after.push_back(std::abs(y[kTheta]));
  };
  r.payload_reach_m = dir * plant.payload_position(s);
  observe(s, 0.0);
  for (int k = 0; k < periods; ++k) {
    const double t = k * T;
    double command = 0.0;
    if (options.clock_us != nullptr) {
      const double t0 = options.clock_us();
      command = controller.step(s, t);
      times_us.push_back(options.clock_us() - t0);
    } else {
      command = controller.step(s, t);
    }
    if (!controller.last_step().ok) ++r.failed_steps;
    double first_force = 0.0;
    const State before = s;
    for (int i = 1; i <= substeps; ++i) {
      driven.advance(command, h);
      s = driven.state();
      if (i == 1) first_force = driven.force_n();
      r.max_force_n = std::max(r.max_force_n, std::abs(driven.force_n()));
      r.max_accel_mps2 = std::max(r.max_accel_mps2, std::abs(driven.acceleration_mps2()));
      observe(s, t + i * h);
    }
    if (options.record_trajectory) r.trajectory.push_back({t, before, command, first_force});
  }
  if (options.record_trajectory) r.trajectory.push_back({periods * T, s, 0.0, 0.0});
  r.trolley_distance_m = dir * s[kX];
  r.stopped = std::abs(s[kV]) <= options.stop_velocity_mps;
  r.stop_time_s = r.stopped ? (ever_moving ? last_moving_t : 0.0) : periods * T;
  for (std::size_t i = 0; i < t_after.size(); ++i) {
    if (t_after[i] >= r.stop_time_s)
      r.residual_swing_rad = std::max(r.residual_swing_rad, theta_after[i]);
  }
  r.solve_us_p50 = percentile(times_us, 0.50);
  r.solve_us_p99 = percentile(times_us, 0.99);
  r.solve_us_max = times_us.empty() ? 0.0 : *std::max_element(times_us.begin(), times_us.end());
  return r;
}

}  // namespace craned
