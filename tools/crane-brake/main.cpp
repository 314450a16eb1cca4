// crane-brake: simulates one braking on the nonlinear plant with the chosen
// braking controller and prints one JSON object with the braking figures:
//   {"controller", "v0", "theta0", "thetadot0", "trolley_distance_m",
//    "payload_reach_m", "stop_time_s", "max_swing_rad", "residual_swing_rad",
//    "max_force_n", "solve_us_p50", "solve_us_p99", "max_speed_mps"}
//
//   crane-brake --config config/crane.yaml --v0 0.2 [--theta0 R] [--thetadot0 R]
//               [--controller optimal|paper|ua] [--drive force|velocity]
//               [--rope-length L] [--speed-bound initial|vmax] [--csv FILE]
//
// The braking decision is at t = 0 with the trolley at x = 0; 20 s are
// simulated, the command (force, or the drive's speed setpoint with
// --drive velocity) held per period T (craned::simulate_braking).
// max_speed_mps is the largest |v| after the decision, max_force_n the
// largest force on the trolley (in velocity mode: what the drive applied).
// --drive and --rope-length override crane.drive.mode and
// crane.rope_length_m, --speed-bound braking_mpc.speed_bound.
// --csv writes t,x,v,theta,theta_dot,force per period (force: the force on
// the trolley), and in velocity mode a last column speed_setpoint.
// Exit status: 0 on success, 2 for bad arguments or configuration.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/braking_sim.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/controllers/factory.hpp"
#include "craned/json/json.hpp"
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
  craned::tools::usage_error("crane-brake", message);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Simulate one braking of the crane on the nonlinear plant; prints JSON."};
  std::string config_file;
  std::string controller_kind = "optimal";
  std::string csv_file;
  std::string speed_bound;
  craned::tools::InitialStateFlags flags;
  craned::tools::CraneOverrideFlags overrides;
  app.add_option("--config", config_file, "YAML configuration (crane: and the controller sections)")
      ->required();
  flags.add_to(app);
  app.add_option("--controller", controller_kind, "braking controller: optimal, paper or ua");
  overrides.add_to(app);
  app.add_option(
      "--speed-bound", speed_bound,
      "optimal: initial (|v| never above |v0|) or vmax, overriding braking_mpc.speed_bound");
  app.add_option("--csv", csv_file, "write t,x,v,theta,theta_dot,force per period to FILE");
  craned::tools::add_standard_flags(
      app, "crane-brake",
      {{0, "the braking ran; its JSON on stdout"},
       {2, "bad arguments or configuration (the message names the flag or file:line: key)"}});
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  if (controller_kind != "optimal" && controller_kind != "paper" && controller_kind != "ua") {
    usage_error("--controller: must be one of optimal, paper, ua, got '" + controller_kind + "'");
  }
  flags.require_finite("crane-brake");
  const double v0 = flags.v0, theta0 = flags.theta0, thetadot0 = flags.thetadot0;
  if (app.count("--speed-bound") > 0 && speed_bound != "initial" && speed_bound != "vmax") {
    usage_error("--speed-bound: must be initial or vmax, got '" + speed_bound + "'");
  }

  const craned::CraneFile crane_file = craned::tools::load_crane_or_exit(
      "crane-brake", config_file,
      [&](craned::CraneParams& c) { overrides.apply("crane-brake", app, c); });
  const craned::CraneParams& crane = crane_file.crane;
  std::shared_ptr<const craned::ControllersConfig> config = crane_file.controllers;
  craned::tools::require_in_envelope("crane-brake", crane, flags);
  if (!speed_bound.empty()) {
    auto changed = std::make_shared<craned::ControllersConfig>(*config);
    changed->braking_mpc.speed_bound = speed_bound == "initial"
                                           ? craned::BrakingMpcConfig::SpeedBound::kInitial
                                           : craned::BrakingMpcConfig::SpeedBound::kVmax;
    config = changed;
  }

  std::unique_ptr<craned::Controller> controller;
  try {
    controller = craned::make_braking_controller(controller_kind, crane, *config);
  } catch (const std::exception& e) {
    usage_error(std::string("--controller ") + controller_kind + ": " + e.what());
  }

  craned::BrakingSimOptions options;
  options.duration_s = 20.0;
  options.record_trajectory = !csv_file.empty();
  options.clock_us = &now_us;
  const craned::State initial = craned::make_state(0.0, v0, theta0, thetadot0);
  const craned::BrakingResult r = craned::simulate_braking(crane, *controller, initial, options);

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

  using craned::json::number;
  craned::json::Json j;
  j["controller"] = controller_kind;
  j["v0"] = number(v0);
  j["theta0"] = number(theta0);
  j["thetadot0"] = number(thetadot0);
  j["trolley_distance_m"] = number(r.trolley_distance_m);
  j["payload_reach_m"] = number(r.payload_reach_m);
  j["stop_time_s"] = r.stopped ? number(r.stop_time_s) : nullptr;
  j["max_swing_rad"] = number(r.max_swing_rad);
  j["residual_swing_rad"] = number(r.residual_swing_rad);
  j["max_force_n"] = number(r.max_force_n);
  j["solve_us_p50"] = number(r.solve_us_p50);
  j["solve_us_p99"] = number(r.solve_us_p99);
  j["max_speed_mps"] = number(r.max_speed_mps);
  std::printf("%s\n", craned::json::dump(j).c_str());
  return 0;
}
