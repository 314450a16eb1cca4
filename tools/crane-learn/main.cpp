// crane-learn: offline learning of the safe braking distance on the
// nonlinear plant (paper Fig. 3a, section 4.1), the never-short state
// predictor, and the evaluation of both. See docs/safe-distance.md.
//
//   crane-learn --config config/crane.yaml [--normal fast|mpc|ua] [--braking optimal|paper|ua]
//               [--vmax 0.3] [--dv 0.02] --out FILE.yaml [--plot FILE.png] [--json]
//               [--degree 3] [--free-intercept] [--velocity-only]
//               [--grid-v 25] [--grid-theta 9] [--grid-omega 13] [--check-refinement 2]
//               [--refine-above M]
//               [--envelope-theta RAD] [--envelope-omega RAD] [--jobs N]
//   crane-learn --config config/crane.yaml --evaluate N --model FILE.yaml [--seed S]
//               [--adversarial-starts 10] [--adversarial-evaluations 60] [--jobs N]
//
// Learning prints (with --json) {"samples": [...], "coefficients": [...],
// "rms_m", "max_residual_m", "margin_m"} and a summary of the state grid on
// stderr. Evaluation prints one JSON object (keys in docs/safe-distance.md):
// the error distributions (predicted - actual) of both predictors on N
// held-out states drawn uniformly from the model's envelope with seed S
// (chosen at run time and printed when not given), the adversarial search
// and the physics check of the file. Exit status 0 (also when the evaluation
// finds an optimistic state: read "optimistic"), 2 for bad arguments or a
// model that is refused.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <string>

#include "craned/controllers/factory.hpp"
#include "craned/json/json.hpp"
#include "craned/model/plant.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/learning.hpp"
#include "craned/safety/offline/model_fitting.hpp"
#include "craned/safety/safety_cycle.hpp"
#include "craned/tools/cli.hpp"
#include "craned/tools/plot.hpp"

namespace {

using namespace craned;
using namespace craned::safety;

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

[[noreturn]] void fail(const std::string& message) {
  std::cerr << "crane-learn: " << message << "\n";
  std::exit(2);
}

json::Json samples_json(const SafeDistanceModel& m) {
  using json::number;
  json::Json samples = json::Json::array();
  for (const VelocitySample& s : m.samples()) {
    samples.push_back({{"v", number(s.v_mps)},
                       {"trolley_distance_m", number(s.trolley_distance_m)},
                       {"payload_reach_m", number(s.payload_reach_m)},
                       {"stop_time_s", number(s.stop_time_s)},
                       {"max_swing_rad", number(s.max_swing_rad)}});
  }
  json::Json coefficients = json::Json::array();
  for (double c : m.coefficients()) coefficients.push_back(number(c));
  return {{"samples", samples},
          {"coefficients", coefficients},
          {"rms_m", number(m.rms_m())},
          {"max_residual_m", number(m.max_residual_m())},
          {"margin_m", number(m.margin_m())}};
}

json::Json stats_json(const ErrorStats& s) {
  using json::number;
  return {{"min_m", number(s.min_m)},
          {"median_m", number(s.median_m)},
          {"p95_m", number(s.p95_m)},
          {"max_m", number(s.max_m)},
          {"optimistic", s.optimistic}};
}

json::Json state_json(const State& s) {
  using json::number;
  return {{"v", number(s[kV])}, {"theta", number(s[kTheta])}, {"theta_dot", number(s[kThetaDot])}};
}

// Fig. 5/9: the samples and the fitted curve (and the curve with its margin).
void plot(const SafeDistanceModel& m, const std::string& png, const std::string& title) {
  std::string coeffs;
  for (std::size_t i = 0; i < m.coefficients().size(); ++i) {
    const int power = static_cast<int>(i) + (m.spec().through_origin ? 1 : 0);
    const double c = m.coefficients()[i];
    coeffs += std::string(i == 0 ? (c < 0 ? "-" : "") : (c < 0 ? " - " : " + ")) +
              num(std::abs(c)) + (power ? " v^" + std::to_string(power) : "");
  }
  // The tools' one plotting module (craned/tools/plot.hpp).
  plotting::Curve samples{"samples (nonlinear plant)", {}, {}, "points pt 3 ps 2 lc 'black'"};
  for (const VelocitySample& s : m.samples()) {
    samples.x.push_back(s.v_mps);
    samples.y.push_back(s.payload_reach_m);
  }
  plotting::Curve fit{"least-squares fit", {}, {}, "lines lw 2 lc 'red'"};
  plotting::Curve used{"fit + margin (used online)", {}, {}, "lines dt 2 lw 2 lc 'red'"};
  for (int i = 0; i <= 200; ++i) {
    const double v = m.v_max_mps() * i / 200.0;
    fit.x.push_back(v);
    fit.y.push_back(m.fitted(v));
    used.x.push_back(v);
    used.y.push_back(m.predict(v));
  }
  plotting::Figure f;
  f.title = title + "\nx_d = " + coeffs;
  f.xlabel = "braking speed v (m/s)";
  f.height_px = 600;
  f.panels.push_back(plotting::Panel{"payload reach x_d (m)", {samples, fit, used}, {}});
  try {
    plotting::render_png(f, png);
  } catch (const std::exception& e) {
    fail(e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crane-learn: learn and evaluate the safe braking distance"};
  std::string config_file, normal = "mpc", braking = "optimal", out_file, plot_file, model_file;
  double vmax = -1.0, dv = 0.02, envelope_theta = 0.0, envelope_omega = 0.0;
  bool print_json = false, velocity_only = false, free_intercept = false;
  int degree = 3, evaluate = 0, jobs = 1, adversarial_starts = 10, adversarial_evaluations = 60;
  std::uint64_t seed = 0;
  StateGridSpec grid;
  app.add_option("--config", config_file,
                 "crane configuration (crane: and the controller sections)")
      ->required();
  app.add_option("--normal", normal,
                 "normal controller that accelerates the crane: fast | mpc | ua");
  app.add_option("--braking", braking, "braking controller: optimal | paper | ua");
  app.add_option("--vmax", vmax, "largest braking speed sampled, m/s (default: crane.v_max_mps)");
  app.add_option("--dv", dv, "speed step between samples, m/s");
  app.add_option("--out", out_file, "learned model file to write (YAML)");
  app.add_option("--plot", plot_file, "PNG of the samples and the fitted curve");
  app.add_flag("--json", print_json, "print the samples and the fit as JSON");
  app.add_option("--degree", degree, "polynomial degree (1..6)");
  app.add_flag("--free-intercept", free_intercept,
               "fit a constant term too (default: through the origin)");
  app.add_flag("--velocity-only", velocity_only, "do not learn the state-aware grid");
  app.add_option("--grid-v", grid.v_nodes,
                 "state grid: speed nodes per direction of travel, over [0, v]");
  app.add_option("--grid-theta", grid.theta_nodes, "state grid: swing angle nodes");
  app.add_option("--grid-omega", grid.omega_nodes, "state grid: swing rate nodes");
  app.add_option("--check-refinement", grid.check_refinement,
                 "state grid: sub-intervals per cell edge of the check lattice (even: rough cells "
                 "can be refined)");
  app.add_option("--refine-above", grid.refine_above_m,
                 "state grid: refine a cell whose reach margin exceeds this, m (<= 0: never)");
  app.add_option("--refine-depth", grid.refine_depth, "state grid: levels of refinement (0-3)");
  app.add_option(
      "--envelope-theta", envelope_theta,
      "state envelope: |theta| bound, rad (default: from the normal controller's survey)");
  app.add_option("--envelope-omega", envelope_omega,
                 "state envelope: |sqrt(l/g) theta_dot| bound, rad (default: from the survey)");
  app.add_option("--jobs", jobs, "threads for the braking runs (the result does not depend on it)");
  app.add_option("--evaluate", evaluate, "evaluate both predictors on N held-out random states");
  app.add_option("--model", model_file, "learned model to evaluate");
  app.add_option("--seed", seed, "held-out seed for --evaluate (default: chosen at run time)");
  app.add_option("--adversarial-starts", adversarial_starts,
                 "--evaluate: adversarial searches, from the worst held-out states");
  app.add_option("--adversarial-evaluations", adversarial_evaluations,
                 "--evaluate: braking runs per adversarial search");
  craned::tools::add_standard_flags(
      app, "crane-learn",
      {{0, "learned (or evaluated); the model file written"},
       {2, "bad arguments, configuration, model file, or a file that cannot be written"}});
  CRANED_TOOL_PARSE(app, argc, argv);

  try {
    const CraneParams crane = load_crane_params(config_file);
    config::MapReader root = config::MapReader::from_file(config_file);
    const std::shared_ptr<const ControllersConfig> controllers =
        read_controllers_config(root, crane);
    if (normal != "fast" && normal != "mpc" && normal != "ua") {
      fail("--normal must be fast, mpc or ua, got '" + normal + "'");
    }
    if (braking != "optimal" && braking != "paper" && braking != "ua") {
      fail("--braking must be optimal, paper or ua, got '" + braking + "'");
    }
    if (jobs < 1 || jobs > 64) fail("--jobs must be in [1, 64], got " + std::to_string(jobs));
    BrakingRunSettings run;

    if (evaluate > 0) {
      if (model_file.empty()) fail("--evaluate needs --model FILE.yaml");
      if (adversarial_starts < 0 || adversarial_evaluations < 0) {
        fail("--adversarial-starts and --adversarial-evaluations must be >= 0");
      }
      if (app.count("--seed") == 0) seed = std::random_device{}();
      std::cerr << "crane-learn: evaluating " << model_file << " on " << evaluate
                << " held-out states, seed " << seed << "\n";
      const ModelFingerprints expected =
          SafetyCycle::expected_fingerprints(crane, *controllers, normal, braking);
      PhysicsCheckReport physics;
      const LearnedModel model = load_checked_model(model_file, crane, expected, &physics);
      StateEnvelope envelope;
      if (model.state) {
        envelope = model.state->envelope();
      } else {
        envelope = default_envelope(crane, survey_normal_controller(crane, *controllers, normal));
      }
      const PredictorEvaluation e = evaluate_predictors(crane, *controllers, braking, model,
                                                        envelope, evaluate, seed, run, jobs);
      const double sqrt_g_over_l = std::sqrt(crane.gravity_mps2 / crane.rope_length_m);
      using json::number;
      json::Json j;
      j["states"] = evaluate;
      j["seed"] = seed;
      j["amplitude_max_rad"] = number(std::hypot(envelope.theta_rad, envelope.omega_rad));
      j["v_max_mps"] = number(crane.v_max_mps);
      j["normal"] = normal;
      j["braking"] = braking;
      j["envelope"] = {{"v_mps", number(envelope.v_mps)},
                       {"theta_rad", number(envelope.theta_rad)},
                       {"theta_dot_radps", number(envelope.omega_rad * sqrt_g_over_l)}};
      j["velocity"] = stats_json(error_stats(e.velocity_error_m));
      j["state"] = model.state ? stats_json(error_stats(e.state_error_m)) : json::Json(nullptr);
      j["state_stop_time"] = nullptr;
      j["margin_use"] = nullptr;
      j["state_target"] = nullptr;
      j["adversarial"] = nullptr;
      if (model.state) {
        const ErrorStats stop = error_stats(e.state_stop_error_s);
        j["state_stop_time"] = {{"min_s", number(stop.min_m)},
                                {"median_s", number(stop.median_m)},
                                {"p95_s", number(stop.p95_m)},
                                {"max_s", number(stop.max_m)},
                                {"optimistic", stop.optimistic}};
        const ErrorStats use = error_stats(e.state_margin_use);
        j["margin_use"] = {{"median", number(use.median_m)},
                           {"p95", number(use.p95_m)},
                           {"max", number(use.max_m)}};
        const OverPredictionStats over = over_prediction_stats(e.state_error_m, e.actual_m);
        j["state_target"] = {{"median_ratio", number(over.median_ratio)},
                             {"p95_ratio", number(over.p95_ratio)},
                             {"met", over.target_met}};
        const AdversarialResult adv =
            adversarial_search(crane, *controllers, braking, model, e, adversarial_starts,
                               adversarial_evaluations, run, jobs);
        if (!adv.starts.empty()) {
          j["adversarial"] = {{"starts", adv.starts.size()},
                              {"evaluations", adv.evaluations},
                              {"worst_shortfall_m", number(adv.worst_shortfall_m)},
                              {"worst_state", state_json(adv.worst)},
                              {"optimistic", adv.optimistic}};
        }
      }
      j["physics_check"] = {{"checked", physics.checked},
                            {"unknown", physics.unknown},
                            {"seconds", number(physics.seconds)}};
      std::cout << json::dump(j) << "\n";
      return 0;
    }

    if (out_file.empty()) fail("--out FILE.yaml is required (or --evaluate N)");
    if (vmax < 0.0) vmax = crane.v_max_mps;
    if (!(vmax > 0.0) || vmax > crane.v_max_mps + 1e-12) {
      fail("--vmax must be in (0, crane.v_max_mps = " + num(crane.v_max_mps) + "], got " +
           num(vmax));
    }
    if (!(dv > 0.0) || dv > vmax) fail("--dv must be in (0, --vmax], got " + num(dv));
    if (degree < 1 || degree > 6) fail("--degree must be in [1, 6], got " + std::to_string(degree));
    if (!std::isfinite(envelope_theta) || envelope_theta < 0.0 || !std::isfinite(envelope_omega) ||
        envelope_omega < 0.0) {
      fail("--envelope-theta and --envelope-omega must be finite and > 0");
    }

    VelocityLearnSettings learn;
    learn.v_max_mps = vmax;
    learn.dv_mps = dv;
    learn.run = run;
    const LearnedSamples learned =
        learn_velocity_samples(crane, *controllers, normal, braking, learn);
    const std::vector<VelocitySample>& samples = learned.samples;
    for (double v_k : learned.merged_targets) {
      std::cerr << "crane-learn: v_k = " << num(v_k)
                << " m/s was reached in the same period as the previous v_k; recorded once\n";
    }
    LearnedModel model;
    model.fingerprints = SafetyCycle::expected_fingerprints(crane, *controllers, normal, braking);
    model.rope_length_m = crane.rope_length_m;
    model.gravity_mps2 = crane.gravity_mps2;
    model.v_max_mps = crane.v_max_mps;
    model.dv_mps = dv;
    model.velocity = fit_safe_distance_model(samples, PolynomialSpec{degree, !free_intercept});
    if (!velocity_only) {
      const EnvelopeSurvey survey = survey_normal_controller(crane, *controllers, normal);
      StateEnvelope envelope = default_envelope(crane, survey);
      if (envelope_theta > 0.0) envelope.theta_rad = envelope_theta;
      if (envelope_omega > 0.0) envelope.omega_rad = envelope_omega;
      std::cerr << "crane-learn: normal controller '" << normal << "' over " << survey.moves
                << " moves: |v| <= " << num(survey.max_speed_mps)
                << " m/s, |theta| <= " << num(survey.max_theta_rad)
                << " rad, |sqrt(l/g) theta_dot| <= " << num(survey.max_omega_rad)
                << " rad (amplitude " << num(survey.max_amplitude_rad)
                << ")\ncrane-learn: envelope |v| <= " << num(envelope.v_mps)
                << " m/s, |theta| <= " << num(envelope.theta_rad)
                << " rad, |sqrt(l/g) theta_dot| <= " << num(envelope.omega_rad) << " rad\n";
      // The default region counts fit the default grid; a smaller grid gets
      // as many regions as it has cells along an axis (never more).
      grid.region_v = std::min(grid.region_v, 2 * (grid.v_nodes - 1));
      grid.region_theta = std::min(grid.region_theta, grid.theta_nodes - 1);
      grid.region_omega = std::min(grid.region_omega, grid.omega_nodes - 1);
      StateLearnReport report;
      model.state = learn_state_predictor(
          [&]() { return make_braking_controller(braking, crane, *controllers); }, crane, envelope,
          grid, run, jobs, &report);
      std::cerr << "crane-learn: state grid " << grid.v_nodes << " x " << grid.theta_nodes << " x "
                << grid.omega_nodes << " nodes, " << report.lattice_runs
                << " braking runs on the check lattice, " << report.refined_cells
                << " cells refined (" << report.refinement_blocks << " blocks over "
                << grid.refine_depth << " levels) with " << report.refinement_runs
                << " more runs, in " << num(report.seconds)
                << " s; cell reach margin (refined: mean of the sub-cells) median "
                << num(report.median_reach_margin_m) << " m, largest "
                << num(report.largest_reach_margin_m) << " m; largest lattice error "
                << num(report.largest_lattice_error_m) << " m; largest stop-time margin "
                << num(report.largest_stop_margin_s) << " s; largest swing "
                << num(report.largest_swing_rad) << " rad; reversal "
                << num(model.state->data().reversal_mps) << " m/s\n";
    }
    // The self-check: every learned reach at or above what physics allows
    // (all nodes; start-up checks the subset of default_load_physics_check()).
    PhysicsCheckOptions all;
    all.stride = 1;
    const PhysicsCheckReport physics = check_learned_physics(model, crane, out_file, all);
    std::cerr << "crane-learn: physics check passed (" << physics.checked << " LP questions, "
              << physics.unknown << " undecided, " << num(physics.seconds) << " s)\n";
    save_learned_model(model, out_file);
    if (!plot_file.empty()) {
      plot(model.velocity, plot_file,
           "Safe braking distance: normal " + normal + ", braking " + braking + " (" +
               std::to_string(samples.size()) + " samples)");
    }
    if (print_json) std::cout << json::dump(samples_json(model.velocity)) << "\n";
  } catch (const std::exception& e) {
    fail(e.what());
  }
  return 0;
}
