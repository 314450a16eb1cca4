// crane-move: simulates one positioning move on the nonlinear plant with the
// chosen nominal controller and prints one JSON object with exactly the keys
// of issue 17:
//   {"controller", "distance_m", "arrive_time_s", "max_swing_rad",
//    "residual_swing_rad", "max_speed_mps", "overshoot_m", "solve_us_p99"}
//
//   crane-move --config config/crane.yaml --distance D [--controller fast|mpc|ua]
//              [--v0 V] [--theta0 R] [--thetadot0 R] [--max-duration S] [--csv FILE]
//              [--drive force|velocity] [--rope-length L]
//
// The GOTO is at t = 0 with the trolley at x = 0, at rest or in the given
// state (a new GOTO while moving and swinging); D is signed. Arrival: within
// 5 mm of the target, |v| < 2 mm/s, |theta| < 2 mrad, and staying so for 5 s
// (craned::simulate_move); arrive_time_s is null when that never happens
// within --max-duration (default |D| / v_max + 40 s). residual_swing_rad is
// the largest |theta| over the 5 s after arrival, overshoot_m the largest
// trolley position past the target in the move direction, solve_us_p99 the
// 99th percentile of the wall-clock time of step() over the run.
// --drive and --rope-length override crane.drive.mode and crane.rope_length_m
// (velocity: the controllers command the drive's speed loop).
// Exit status: 0 on success, 2 for bad arguments or configuration.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/factory.hpp"
#include "craned/controllers/move_sim.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/tools/cli.hpp"
#include "craned/tools/crane_input.hpp"

namespace {

using craned::tools::number_text;

double now_us() {
  using namespace std::chrono;
  return static_cast<double>(
             duration_cast<nanoseconds>(steady_clock::now().time_since_epoch()).count()) *
         1e-3;
}

[[noreturn]] void usage_error(const std::string& message) {
  craned::tools::usage_error("crane-move", message);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Simulate one positioning move of the crane on the nonlinear plant; prints JSON."};
  std::string config_file;
  std::string controller_kind = "fast";
  std::string csv_file;
  double distance_m = 0.0;
  double max_duration_s = 0.0;
  craned::tools::InitialStateFlags flags;
  craned::tools::CraneOverrideFlags overrides;
  app.add_option("--config", config_file, "YAML configuration (crane: and the controller sections)")
      ->required();
  app.add_option("--distance", distance_m, "move by this distance, m (signed)")->required();
  app.add_option("--controller", controller_kind, "nominal controller: fast, mpc or ua");
  flags.add_to(app, false);
  app.add_option("--max-duration", max_duration_s, "longest simulated time, s");
  overrides.add_to(app);
  app.add_option("--csv", csv_file, "write t,x,v,theta,theta_dot,force per period to FILE");
  craned::tools::add_standard_flags(
      app, "crane-move",
      {{0, "the move ran; its JSON on stdout"},
       {2, "bad arguments or configuration (the message names the flag or file:line: key)"}});
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  if (controller_kind != "fast" && controller_kind != "mpc" && controller_kind != "ua") {
    usage_error("--controller: must be one of fast, mpc, ua, got '" + controller_kind + "'");
  }
  if (!std::isfinite(distance_m) || std::abs(distance_m) > 1e4) {
    usage_error("--distance: must be a finite distance within +-1e4 m, got " +
                number_text(distance_m));
  }
  if (!std::isfinite(max_duration_s) || max_duration_s < 0.0 || max_duration_s > 1e5) {
    usage_error("--max-duration: must be in [0, 1e5] s (0: automatic), got " +
                number_text(max_duration_s));
  }
  flags.require_finite("crane-move");
  const double v0 = flags.v0, theta0 = flags.theta0, thetadot0 = flags.thetadot0;

  const craned::CraneFile crane_file = craned::tools::load_crane_or_exit(
      "crane-move", config_file,
      [&](craned::CraneParams& c) { overrides.apply("crane-move", app, c); });
  const craned::CraneParams& crane = crane_file.crane;
  const std::shared_ptr<const craned::ControllersConfig>& config = crane_file.controllers;
  craned::tools::require_in_envelope("crane-move", crane, flags);

  std::unique_ptr<craned::NominalController> controller;
  try {
    controller = craned::make_nominal_controller(controller_kind, crane, *config);
  } catch (const std::exception& e) {
    usage_error(std::string("--controller ") + controller_kind + ": " + e.what());
  }

  craned::MoveSimOptions options;
  options.max_duration_s = max_duration_s;
  options.record_trajectory = !csv_file.empty();
  options.clock_us = &now_us;
  const craned::MoveSimResult r = craned::simulate_move(
      crane, *controller, craned::make_state(0.0, v0, theta0, thetadot0), distance_m, options);

  if (!csv_file.empty()) {
    std::FILE* f = std::fopen(csv_file.c_str(), "w");
    if (f == nullptr) usage_error("--csv: cannot write '" + csv_file + "'");
    const bool speed = crane.velocity_mode();
    std::fprintf(f, speed ? "t,x,v,theta,theta_dot,force,speed_setpoint\n"
                          : "t,x,v,theta,theta_dot,force\n");
    for (const craned::BrakingSample& s : r.trajectory) {
      std::fprintf(f, "%.4f,%.9g,%.9g,%.9g,%.9g,%.9g", s.t_s, s.state[craned::kX],
                   s.state[craned::kV], s.state[craned::kTheta], s.state[craned::kThetaDot],
                   s.force_n);
      if (speed) std::fprintf(f, ",%.9g", s.command);
      std::fprintf(f, "\n");
    }
    std::fclose(f);
  }

  std::printf(
      "{\"controller\": \"%s\", \"distance_m\": %s, \"arrive_time_s\": %s, "
      "\"max_swing_rad\": %.6f, \"residual_swing_rad\": %.6f, \"max_speed_mps\": %.6f, "
      "\"overshoot_m\": %.6f, \"solve_us_p99\": %.2f}\n",
      controller_kind.c_str(), number_text(distance_m).c_str(),
      r.arrived ? number_text(r.arrive_time_s).c_str() : "null", r.max_swing_rad,
      r.residual_swing_rad, r.max_speed_mps, std::max(0.0, r.overshoot_m), r.solve_us_p99);
  return 0;
}
