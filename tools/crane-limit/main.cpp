// crane-limit: the physical limits of the crane from one state, on the
// linearised plant within the force, speed and swing limits.
//
// Braking (craned::compute_braking_limit, paper-notes.md): the shortest
// payload reach without reversing, ending at rest. Prints one JSON object:
//   {"v0", "theta0", "thetadot0", "limit_payload_reach_m"}
//   crane-limit --config config/crane.yaml --v0 0.2 [--theta0 R] [--thetadot0 R]
//               [--horizon-steps N] [--speed-bound none|vmax|initial]
// --speed-bound: no cap on the speed (default: the LP of paper-notes.md),
// |v| <= max(v_max, |v0|), or |v| <= |v0| (the stop a drive's SS1 / SBR
// monitoring accepts; BrakingMpc's speed_bound: initial). --horizon-steps
// defaults to craned::default_limit_horizon_steps (120 for the paper's crane).
//
// Both take --drive force|velocity (velocity: the input is the speed
// setpoint of crane.drive's speed loop, bounded by its acceleration limit
// instead of the force limit) and --rope-length L, overriding the config.
//
// Positioning (craned::compute_move_limit, issue 17): the minimum time to
// move by D m (signed) and be at rest there, from rest or from the state
// given by --v0/--theta0/--thetadot0. Prints exactly
//   {"distance_m", "min_time_s"}
//   crane-limit --config config/crane.yaml --move 1.8 [--v0 V] [--theta0 R] [--thetadot0 R]
// Exit status: 0 on success, 2 for bad arguments or configuration, 1 when
// the LP has no solution.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/braking_limit.hpp"
#include "craned/controllers/move_limit.hpp"
#include "craned/json/json.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/tools/cli.hpp"
#include "craned/tools/crane_input.hpp"

namespace {

using craned::tools::number_text;
[[noreturn]] void usage_error(const std::string& message) {
  craned::tools::usage_error("crane-limit", message);
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "The physical limit of braking (shortest payload reach) from one state; prints JSON."};
  std::string config_file;
  craned::tools::InitialStateFlags initial;
  int horizon = 0;
  double move_m = 0.0;
  std::string speed_bound = "none";
  craned::tools::CraneOverrideFlags overrides;
  app.add_option("--config", config_file, "YAML configuration with the crane: section")->required();
  initial.add_to(app, false);
  app.add_option("--horizon-steps", horizon,
                 "periods until rest is required (braking; default: follows the crane)");
  app.add_option("--speed-bound", speed_bound, "braking: none, vmax or initial");
  overrides.add_to(app);
  app.add_option("--move", move_m, "minimum rest-to-rest time over this distance, m (signed)");
  craned::tools::add_standard_flags(
      app, "crane-limit",
      {{0, "the limit was found; its JSON on stdout"},
       {1, "the LP has no solution (no feasible braking or move)"},
       {2, "bad arguments or configuration (the message names the flag or file:line: key)"}});
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const bool move = app.count("--move") > 0;
  if (!move && app.count("--v0") == 0) usage_error("--v0 is required (or --move D)");
  if (move && app.count("--horizon-steps") > 0) {
    usage_error("--horizon-steps: applies to the braking limit only, not to --move");
  }
  if (move && app.count("--speed-bound") > 0) {
    usage_error("--speed-bound: applies to the braking limit only, not to --move");
  }
  if (speed_bound != "none" && speed_bound != "vmax" && speed_bound != "initial") {
    usage_error("--speed-bound: must be none, vmax or initial, got '" + speed_bound + "'");
  }
  if (move && !std::isfinite(move_m)) {
    usage_error("--move: must be a finite distance in m, got " + number_text(move_m));
  }
  initial.require_finite("crane-limit");
  const double v0 = initial.v0, theta0 = initial.theta0, thetadot0 = initial.thetadot0;
  if (app.count("--horizon-steps") > 0 && (horizon < 2 || horizon > 2000)) {
    usage_error("--horizon-steps: must be in [2, 2000], got " + std::to_string(horizon));
  }
  craned::CraneParams crane;
  try {
    crane = craned::load_crane_params(config_file);
  } catch (const craned::config::ConfigError& e) {
    usage_error(std::string("--config ") + config_file + ": " + e.what());
  }
  overrides.apply("crane-limit", app, crane);
  if (std::abs(v0) > crane.v_max_mps) {
    usage_error("--v0: |v0| must be <= v_max = " + number_text(crane.v_max_mps) + " m/s, got " +
                number_text(v0));
  }
  if (crane.swing_amplitude_rad(theta0, thetadot0) > crane.theta_max_rad) {
    usage_error("--theta0 " + number_text(theta0) + " --thetadot0 " + number_text(thetadot0) +
                ": swing amplitude above theta_max = " + number_text(crane.theta_max_rad) + " rad");
  }
  if (move) {
    const craned::MoveLimit limit =
        craned::compute_move_limit(crane, craned::make_state(0.0, v0, theta0, thetadot0), move_m);
    if (!limit.ok) {
      std::fprintf(stderr, "crane-limit: --move %s: no verified rest-to-rest plan was found\n",
                   number_text(move_m).c_str());
      return 1;
    }
    std::printf("{\"distance_m\": %s, \"min_time_s\": %s}\n", number_text(move_m).c_str(),
                number_text(limit.min_time_s).c_str());
    return 0;
  }
  craned::BrakingLimitOptions options;
  options.horizon_steps = horizon;
  using SB = craned::BrakingLimitOptions::SpeedBound;
  options.speed_bound = speed_bound == "initial" ? SB::kInitial
                        : speed_bound == "vmax"  ? SB::kVmax
                                                 : SB::kNone;
  const craned::BrakingLimit limit =
      craned::compute_braking_limit(crane, craned::make_state(0.0, v0, theta0, thetadot0), options);
  if (!limit.ok) {
    std::fprintf(stderr, "crane-limit: the LP was not solved (QP status %d)\n", limit.qp_status);
    return 1;
  }
  using craned::json::number;
  craned::json::Json j;
  j["v0"] = number(v0);
  j["theta0"] = number(theta0);
  j["thetadot0"] = number(thetadot0);
  j["limit_payload_reach_m"] = number(limit.payload_reach_m);
  std::printf("%s\n", craned::json::dump(j).c_str());
  return 0;
}
