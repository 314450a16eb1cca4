// The crane and the initial state of the offline tools that simulate one
// run (crane-brake, crane-move): the crane file read strictly
// (load_crane_file), and the state at the start checked against the crane's
// limits and the operating envelope. Each error is a usage error (exit 2)
// naming the flag and the value.
#pragma once

#include <cmath>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/crane_file.hpp"
#include "craned/tools/cli.hpp"

namespace craned::tools {

/// `--config FILE`, or a usage error with the reader's file:line: key message.
inline CraneFile load_crane_or_exit(const std::string& program, const std::string& file) {
  try {
    return load_crane_file(file);
  } catch (const config::ConfigError& e) {
    usage_error(program, "--config " + file + ": " + e.what());
  }
}

/// |v0| <= v_max and the swing amplitude inside 0.75 theta_max (the operating
/// envelope the controllers are checked over), or a usage error.
inline void require_in_envelope(const std::string& program, const CraneParams& crane,
                                const InitialStateFlags& s) {
  if (std::abs(s.v0) > crane.v_max_mps) {
    usage_error(program, "--v0: |v0| must be <= v_max = " + number_text(crane.v_max_mps) +
                             " m/s, got " + number_text(s.v0));
  }
  const double amplitude = crane.swing_amplitude_rad(s.theta0, s.thetadot0);
  const double envelope = 0.75 * crane.theta_max_rad;
  if (amplitude > envelope * (1.0 + 1e-9)) {
    usage_error(
        program,
        "--theta0 " + number_text(s.theta0) + " --thetadot0 " + number_text(s.thetadot0) +
            ": swing amplitude sqrt(theta^2 + l/g theta_dot^2) = " + number_text(amplitude) +
            " rad is outside the operating envelope (<= 0.75 theta_max = " + number_text(envelope) +
            " rad)");
  }
}

}  // namespace craned::tools
