#include "craned/model/plant.hpp"

#include <cmath>

namespace craned {

double NonlinearPlant::trolley_acceleration(const State& s, double force_n) const {
  const double M = p_.trolley_mass_kg, m = p_.payload_mass_kg, l = p_.rope_length_m,
               g = p_.gravity_mps2;
  const double st = std::sin(s[kTheta]), ct = std::cos(s[kTheta]);
  const double td = s[kThetaDot];
  return (m * g * st * ct + m * l * td * td * st + force_n) / (M + m * st * st);
}

State NonlinearPlant::derivative(const State& s, double force_n) const {
  const double l = p_.rope_length_m, g = p_.gravity_mps2;
  const double a = trolley_acceleration(s, force_n);
  const double theta_dd = (-std::cos(s[kTheta]) * a - g * std::sin(s[kTheta])) / l;
  State d;
  d << s[kV], a, s[kThetaDot], theta_dd;
  return d;
}

State NonlinearPlant::step(const State& s, double force_n, double duration_s) const {
  if (!(duration_s > 0.0)) return s;
  const int n = static_cast<int>(std::ceil(duration_s / kMaxSubstep_s - 1e-9));
  const double h = duration_s / n;
  State y = s;
  for (int i = 0; i < n; ++i) {
    const State k1 = derivative(y, force_n);
    const State k2 = derivative(y + 0.5 * h * k1, force_n);
    const State k3 = derivative(y + 0.5 * h * k2, force_n);
    const State k4 = derivative(y + h * k3, force_n);
    y += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return y;
}

double NonlinearPlant::energy(const State& s) const {
  const double M = p_.trolley_mass_kg, m = p_.payload_mass_kg, l = p_.rope_length_m,
               g = p_.gravity_mps2;
  const double v = s[kV], td = s[kThetaDot], ct = std::cos(s[kTheta]);
  return 0.5 * (M + m) * v * v + m * l * v * td * ct + 0.5 * m * l * l * td * td +
         m * g * l * (1.0 - ct);
}

double NonlinearPlant::momentum(const State& s) const {
  const double M = p_.trolley_mass_kg, m = p_.payload_mass_kg, l = p_.rope_length_m;
  return (M + m) * s[kV] + m * l * s[kThetaDot] * std::cos(s[kTheta]);
}

double NonlinearPlant::payload_position(const State& s) const {
  return s[kX] + p_.rope_length_m * std::sin(s[kTheta]);
}

}  // namespace craned
