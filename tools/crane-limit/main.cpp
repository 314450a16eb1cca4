// crane-limit: the physical limit of braking from one state: the shortest
// payload reach any controller can achieve on the linearised plant within
// the force and swing limits, without reversing, ending at rest
// (craned::compute_braking_limit, paper-notes.md). Prints one JSON object:
//   {"v0", "theta0", "thetadot0", "limit_payload_reach_m"}
//
//   crane-limit --config config/crane.yaml --v0 0.2 [--theta0 R] [--thetadot0 R]
//               [--horizon-steps N]
// Exit status: 0 on success, 2 for bad arguments or configuration, 1 when
// the LP has no solution.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <string>

#include "craned/controllers/braking_limit.hpp"
#include "craned/config/config_reader.hpp"
#include "craned/json/json.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/tools/cli.hpp"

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
  int horizon = craned::BrakingLimitOptions{}.horizon_steps;
  app.add_option("--config", config_file, "YAML configuration with the crane: section")->required();
  initial.add_to(app);
  app.add_option("--horizon-steps", horizon, "periods until rest is required");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  initial.require_finite("crane-limit");
  const double v0 = initial.v0, theta0 = initial.theta0, thetadot0 = initial.thetadot0;
  if (horizon < 2 || horizon > 2000) {
    usage_error("--horizon-steps: must be in [2, 2000], got " + std::to_string(horizon));
  }
  craned::CraneParams crane;
  try {
    crane = craned::load_crane_params(config_file);
  } catch (const craned::config::ConfigError& e) {
    usage_error(std::string("--config ") + config_file + ": " + e.what());
  }
  if (std::abs(v0) > crane.v_max_mps) {
    usage_error("--v0: |v0| must be <= v_max = " + number_text(crane.v_max_mps) + " m/s, got " +
                number_text(v0));
  }
  if (crane.swing_amplitude_rad(theta0, thetadot0) > crane.theta_max_rad) {
    usage_error("--theta0 " + number_text(theta0) + " --thetadot0 " + number_text(thetadot0) +
                ": swing amplitude above theta_max = " + number_text(crane.theta_max_rad) + " rad");
  }
  craned::BrakingLimitOptions options;
  options.horizon_steps = horizon;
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
