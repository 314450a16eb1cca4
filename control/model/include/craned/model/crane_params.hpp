// Physical parameters of the crane and its limits, loaded from the `crane:`
// section of a YAML file (config/crane.yaml holds the paper's crane).
#pragma once

#include <string>

#include "craned/config/config_reader.hpp"

namespace craned {

struct CraneParams {
  double trolley_mass_kg = 20.0;  ///< M
  double payload_mass_kg = 5.0;   ///< m
  double rope_length_m = 1.6;     ///< l
  double gravity_mps2 = 9.8;      ///< g
  double period_s = 0.05;         ///< T, the control period
  double theta_max_rad = 0.02;    ///< the swing limit
  double force_max_n = 10.0;      ///< |F| limit on the trolley
  double v_max_mps = 0.3;         ///< trolley speed limit

  /// Small-swing angular frequency of the linearised plant with the trolley
  /// free: sqrt((M+m) g / (l M)), rad/s.
  double swing_frequency_radps() const;
  /// Swing amplitude of a state: sqrt(theta^2 + (l/g) theta_dot^2), rad.
  double swing_amplitude_rad(double theta_rad, double theta_dot_radps) const;
};

/// Reads and validates the mapping (every key required, finite, in range; no
/// unknown keys). Throws config::ConfigError naming the key and value.
CraneParams read_crane_params(config::MapReader& reader);
/// Reads the `crane:` section of `file`.
CraneParams load_crane_params(const std::string& file);

/// A short stable text identifying the parameters (for learned-model files).
std::string fingerprint(const CraneParams& p);

}  // namespace craned
