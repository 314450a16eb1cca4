// The crane and the initial state of the offline tools that simulate one
// run (crane-brake, crane-move; crane-limit): the crane file read strictly
// (load_crane_file), the --drive / --rope-length overrides of the crane, and
// the state at the start checked against the crane's limits and the
// operating envelope. Each error is a usage error (exit 2)
// naming the flag and the value.
#pragma once

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/crane_file.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/tools/cli.hpp"

namespace craned::tools {

/// `--config FILE`, or a usage error with the reader's file:line: key message.
/// `adjust` (optional) changes the crane before its controllers are read
/// (CraneOverrideFlags::apply of cli.hpp).
inline CraneFile load_crane_or_exit(const std::string& program, const std::string& file,
                                    const std::function<void(CraneParams&)>& adjust = {}) {
  try {
    return load_crane_file(file, adjust);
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

/// --drive force|velocity and --rope-length L: the crane as configured,
/// with its drive mode or rope length overridden (issue 15).
struct CraneOverrideFlags {
  std::string drive;
  double rope_length_m = 0.0;

  void add_to(CLI::App& app) {
    app.add_option("--drive", drive,
                   "drive mode, overriding crane.drive.mode: force (CiA 402 CST) or velocity "
                   "(CSV: the speed loop of crane.drive)");
    app.add_option("--rope-length", rope_length_m,
                   "rope length l, m, overriding crane.rope_length_m");
  }
  /// Applies the flags given, or exits with a usage error naming the flag.
  void apply(const std::string& program, const CLI::App& app, CraneParams& crane) const {
    if (app.count("--rope-length") > 0) {
      if (!std::isfinite(rope_length_m) || rope_length_m <= 0.0 || rope_length_m > 100.0) {
        usage_error(program,
                    "--rope-length: must be in (0, 100] m, got " + number_text(rope_length_m));
      }
      crane.rope_length_m = rope_length_m;
      if (crane.velocity_mode()) {
        const std::string why = check_speed_loop(crane);
        if (!why.empty())
          usage_error(program, "--rope-length: crane.drive.accel_limit_mps2 " + why);
      }
    }
    if (app.count("--drive") > 0) {
      if (drive != "force" && drive != "velocity") {
        usage_error(program, "--drive: must be force or velocity, got '" + drive + "'");
      }
      try {
        set_drive_mode(
            crane, drive == "velocity" ? DriveParams::Mode::kVelocity : DriveParams::Mode::kForce);
      } catch (const std::invalid_argument& e) {
        usage_error(program, "--drive " + drive + ": " + e.what());
      }
    }
  }
};

}  // namespace craned::tools
