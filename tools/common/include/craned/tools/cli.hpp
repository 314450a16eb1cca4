// Small helpers shared by the command-line tools: a usage error that names
// the flag and the value (exit code 2), number formatting for messages, and the
// initial-state flags (--v0 --theta0 --thetadot0) of the braking tools.
#pragma once

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "craned/model/crane_params.hpp"

namespace craned::tools {

/// Prints "PROGRAM: MESSAGE" to stderr and exits with 2.
[[noreturn]] inline void usage_error(const std::string& program, const std::string& message) {
  std::fprintf(stderr, "%s: %s\n", program.c_str(), message.c_str());
  std::exit(2);
}

/// A number for a message (9 significant digits; JSON goes through
/// craned/json/json.hpp, which reads back to the same double).
inline std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

/// The state at the braking decision, from --v0 (required), --theta0, --thetadot0.
struct InitialStateFlags {
  double v0 = 0.0;
  double theta0 = 0.0;
  double thetadot0 = 0.0;

  /// v0_required = false: --v0 defaults to 0 (crane-limit --move).
  void add_to(CLI::App& app, bool v0_required = true) {
    auto* v = app.add_option("--v0", v0, "trolley velocity at the braking decision, m/s");
    if (v0_required) v->required();
    app.add_option("--theta0", theta0, "swing angle at the braking decision, rad");
    app.add_option("--thetadot0", thetadot0, "swing rate at the braking decision, rad/s");
  }
  /// Every value finite, or a usage error naming the flag.
  void require_finite(const std::string& program) const {
    check(program, "--v0", v0);
    check(program, "--theta0", theta0);
    check(program, "--thetadot0", thetadot0);
  }

 private:
  static void check(const std::string& program, const char* flag, double v) {
    if (!std::isfinite(v)) {
      usage_error(program, std::string(flag) + ": must be a finite number, got " + number_text(v));
    }
  }
};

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
