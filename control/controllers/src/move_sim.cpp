#include "craned/controllers/move_sim.hpp"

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

MoveSimResult simulate_move(const CraneParams& crane, NominalController& controller,
                            const State& initial, double distance_m, const MoveSimOptions& o) {
  DrivenPlant driven(crane);
  const double T = crane.period_s;
  const int substeps = static_cast<int>(std::ceil(T / NonlinearPlant::kMaxSubstep_s - 1e-9));
  const double h = T / substeps;
  const double max_s =
      o.max_duration_s > 0.0 ? o.max_duration_s : std::abs(distance_m) / crane.v_max_mps + 40.0;
  const int periods = static_cast<int>(std::ceil(max_s / T - 1e-9));
  const double dir = distance_m < 0.0 ? -1.0 : 1.0;

  MoveSimResult r;
  std::vector<double> times_us;
  times_us.reserve(static_cast<std::size_t>(periods));
  State s = initial;
  s[kX] = 0.0;
  driven.reset(s);
  controller.set_travel_limits(o.x_min_m, o.x_max_m);
  controller.set_target(distance_m);
  controller.start(s, 0.0);

  // The current stretch inside the tolerances: its start and largest |theta|.
  bool inside = false;
  double inside_since = 0.0, inside_swing = 0.0;
  const auto observe = [&](const State& y, double t) {
    r.max_swing_rad = std::max(r.max_swing_rad, std::abs(y[kTheta]));
    r.max_speed_mps = std::max(r.max_speed_mps, std::abs(y[kV]));
    r.overshoot_m = std::max(r.overshoot_m, dir * (y[kX] - distance_m));
    const bool in = std::abs(y[kX] - distance_m) < o.position_tolerance_m &&
                    std::abs(y[kV]) < o.velocity_tolerance_mps &&
                    std::abs(y[kTheta]) < o.swing_tolerance_rad;
    if (in && !inside) {
      inside_since = t;
      inside_swing = 0.0;
    }
    inside = in;
    if (in) inside_swing = std::max(inside_swing, std::abs(y[kTheta]));
  };
  observe(s, 0.0);
  double t = 0.0;
  for (int k = 0; k < periods; ++k) {
    t = k * T;
    double command = 0.0;
    if (o.clock_us != nullptr) {
      const double t0 = o.clock_us();
      command = controller.step(s, t);
      times_us.push_back(o.clock_us() - t0);
    } else {
      command = controller.step(s, t);
    }
    if (!controller.last_step().ok) ++r.failed_steps;
    const State before = s;
    double first_force = 0.0;
    for (int i = 1; i <= substeps; ++i) {
      driven.advance(command, h);
      s = driven.state();
      if (i == 1) first_force = driven.force_n();
      r.max_force_n = std::max(r.max_force_n, std::abs(driven.force_n()));
      observe(s, t + i * h);
    }
    if (o.record_trajectory) r.trajectory.push_back({t, before, command, first_force});
    t = (k + 1) * T;
    if (inside && t - inside_since >= o.settle_s) {
      r.arrived = true;
      break;
    }
  }
  if (o.record_trajectory) r.trajectory.push_back({t, s, 0.0, 0.0});
  r.duration_s = t;
  r.final_state = s;
  if (r.arrived) {
    r.arrive_time_s = inside_since;
    r.residual_swing_rad = inside_swing;
  }
  r.solve_us_p50 = percentile(times_us, 0.50);
  r.solve_us_p99 = percentile(times_us, 0.99);
  r.solve_us_max = times_us.empty() ? 0.0 : *std::max_element(times_us.begin(), times_us.end());
  return r;
}

}  // namespace craned
