// crane-learn: offline learning of the safe braking distance on the
// nonlinear plant (paper Fig. 3a, section 4.1) and evaluation of the
// predictors. See docs/safe-distance.md.
//
//   crane-learn --config config/crane.yaml [--normal fast|mpc|ua] [--braking optimal|paper|ua]
//               [--vmax 0.3] [--dv 0.02] --out FILE.yaml [--plot FILE.png] [--json]
//               [--degree 3] [--free-intercept] [--velocity-only]
//   crane-learn --config config/crane.yaml --evaluate N --model FILE.yaml [--seed S]
//
// Learning prints (with --json) {"samples": [...], "coefficients": [...],
// "rms_m", "max_residual_m", "margin_m"}; evaluation prints the error
// distributions (predicted - actual) of both predictors.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "craned/controllers/factory.hpp"
#include "craned/json/json.hpp"
#include "craned/model/plant.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/learning.hpp"
#include "craned/safety/offline/model_fitting.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace {

using namespace craned;
using namespace craned::safety;

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

void fail(const std::string& message) {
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

// Fig. 5/9: the samples and the fitted curve (and the curve with its margin).
void plot(const SafeDistanceModel& m, const std::string& png, const std::string& title) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("crane-learn-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    std::ofstream d(dir / "samples.dat");
    for (const VelocitySample& s : m.samples()) d << s.v_mps << " " << s.payload_reach_m << "\n";
    std::ofstream c(dir / "curve.dat");
    for (int i = 0; i <= 200; ++i) {
      const double v = m.v_max_mps() * i / 200.0;
      c << v << " " << m.fitted(v) << " " << m.predict(v) << "\n";
    }
  }
  std::string coeffs;
  for (std::size_t i = 0; i < m.coefficients().size(); ++i) {
    const int power = static_cast<int>(i) + (m.spec().through_origin ? 1 : 0);
    const double c = m.coefficients()[i];
    coeffs += std::string(i == 0 ? (c < 0 ? "-" : "") : (c < 0 ? " - " : " + ")) +
              num(std::abs(c)) + (power ? " v^" + std::to_string(power) : "");
  }
  std::ofstream gp(dir / "plot.gp");
  gp << "set terminal pngcairo size 900,600\n"
     << "set output '" << png << "'\n"
     << "set title \"" << title << "\\nx_d = " << coeffs << "\"\n"
     << "set xlabel 'braking speed v (m/s)'\nset ylabel 'payload reach x_d (m)'\nset grid\n"
     << "set key left top\n"
     << "plot '" << (dir / "samples.dat").string()
     << "' with points pt 3 ps 2 lc 'black' title 'samples (nonlinear plant)', "
     << "'" << (dir / "curve.dat").string()
     << "' using 1:2 with lines lw 2 lc 'red' title 'least-squares fit', "
     << "'" << (dir / "curve.dat").string()
     << "' using 1:3 with lines dt 2 lc 'red' title 'fit + margin (used online)'\n";
  gp.close();
  const std::string cmd = "gnuplot '" + (dir / "plot.gp").string() + "'";
  const int rc = std::system(cmd.c_str());
  fs::remove_all(dir);
  if (rc != 0) fail("gnuplot failed (exit status " + std::to_string(rc) + ") writing " + png);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crane-learn: learn and evaluate the safe braking distance"};
  std::string config_file, normal = "mpc", braking = "optimal", out_file, plot_file, model_file;
  double vmax = -1.0, dv = 0.02;
  bool print_json = false, velocity_only = false, free_intercept = false;
  int degree = 3, evaluate = 0;
  std::uint64_t seed = 2026;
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
  app.add_option("--grid-v", grid.v_nodes, "state grid: speed nodes over [-v_max, v_max]");
  app.add_option("--grid-amplitude", grid.amplitude_nodes, "state grid: swing amplitude nodes");
  app.add_option("--grid-phase", grid.phase_nodes, "state grid: swing phase nodes");
  app.add_option("--calibration", grid.calibration_states, "state grid: random calibration states");
  app.add_option("--calibration-seed", grid.calibration_seed, "state grid: calibration seed");
  app.add_option("--evaluate", evaluate, "evaluate both predictors on N held-out random states");
  app.add_option("--model", model_file, "learned model to evaluate");
  app.add_option("--seed", seed, "held-out seed for --evaluate");
  CLI11_PARSE(app, argc, argv);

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
    const double amplitude_max = 0.75 * crane.theta_max_rad;
    BrakingRunSettings run;

    if (evaluate > 0) {
      if (model_file.empty()) fail("--evaluate needs --model FILE.yaml");
      const ModelFingerprints expected =
          SafetyCycle::expected_fingerprints(crane, *controllers, normal, braking);
      const LearnedModel model = load_learned_model(model_file, &expected);
      const PredictorEvaluation e = evaluate_predictors(crane, *controllers, braking, model,
                                                        evaluate, seed, amplitude_max, run);
      json::Json j;
      j["states"] = evaluate;
      j["seed"] = seed;
      j["amplitude_max_rad"] = json::number(amplitude_max);
      j["v_max_mps"] = json::number(crane.v_max_mps);
      j["velocity"] = stats_json(error_stats(e.velocity_error_m));
      j["state"] = model.state ? stats_json(error_stats(e.state_error_m)) : json::Json(nullptr);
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
      grid.amplitude_max_rad = amplitude_max;
      auto brake = make_braking_controller(braking, crane, *controllers);
      model.state = learn_state_predictor(*brake, NonlinearPlant(crane), grid, run);
    }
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
