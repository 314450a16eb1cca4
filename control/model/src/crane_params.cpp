#include "craned/model/crane_params.hpp"

#include <cmath>
#include <cstdio>

namespace craned {

double CraneParams::swing_frequency_radps() const {
  return std::sqrt((trolley_mass_kg + payload_mass_kg) * gravity_mps2 /
                   (rope_length_m * trolley_mass_kg));
}

double CraneParams::swing_amplitude_rad(double theta_rad, double theta_dot_radps) const {
  return std::sqrt(theta_rad * theta_rad +
                   rope_length_m / gravity_mps2 * theta_dot_radps * theta_dot_radps);
}

CraneParams read_crane_params(config::MapReader& r) {
  using config::Range;
  CraneParams p;
  p.trolley_mass_kg = r.number("trolley_mass_kg", Range::open_closed(0.0, 1e6));
  p.payload_mass_kg = r.number("payload_mass_kg", Range::open_closed(0.0, 1e6));
  p.rope_length_m = r.number("rope_length_m", Range::open_closed(0.0, 100.0));
  p.gravity_mps2 = r.number("gravity_mps2", Range::closed(9.7, 9.9));
  p.period_s = r.number("period_s", Range::closed(0.001, 1.0));
  p.theta_max_rad = r.number("theta_max_rad", Range::open_closed(0.0, 0.5));
  p.force_max_n = r.number("force_max_n", Range::open_closed(0.0, 1e7));
  p.v_max_mps = r.number("v_max_mps", Range::open_closed(0.0, 10.0));
  r.finish();
  return p;
}

CraneParams load_crane_params(const std::string& file) {
  auto root = config::MapReader::from_file(file);
  auto section = root.map("crane");
  return read_crane_params(section);
}

std::string fingerprint(const CraneParams& p) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "M=%.6g m=%.6g l=%.6g g=%.6g T=%.6g theta_max=%.6g F_max=%.6g v_max=%.6g",
                p.trolley_mass_kg, p.payload_mass_kg, p.rope_length_m, p.gravity_mps2, p.period_s,
                p.theta_max_rad, p.force_max_n, p.v_max_mps);
  return buf;
}

}  // namespace craned
