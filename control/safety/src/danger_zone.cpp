#include "craned/safety/danger_zone.hpp"

#include <algorithm>
#include <cmath>

namespace craned::safety {

Zone DangerZone::compute(double x_d_m, double theta_rad, double v_rel_mps) const {
  const double expanded_width = s_.payload_width_m * (1.0 + s_.expansion_k);
  Zone z;
  z.latency_travel_m = std::max(v_rel_mps, 0.0) * (s_.period_s + s_.sensor_latency_s);
  z.length_m = expanded_width + x_d_m + s_.rope_length_m * std::sin(theta_rad) + z.latency_travel_m;
  z.area_m2 = z.length_m * s_.payload_height_m * (1.0 + s_.expansion_k);
  z.front_reach_m = z.length_m - 0.5 * expanded_width;
  return z;
}

double DangerZone::impact_speed_mps(double d_m, const Zone& z, double x_d_m, double v_rel_mps) {
  const double v = std::max(v_rel_mps, 0.0);
  if (d_m >= z.front_reach_m) return 0.0;
  // Braking travel left before the front edge meets the obstacle.
  const double room = d_m - (z.front_reach_m - x_d_m);
  if (room <= 0.0 || x_d_m <= 0.0) return v;
  return v * std::sqrt(std::max(0.0, 1.0 - room / x_d_m));
}

}  // namespace craned::safety
