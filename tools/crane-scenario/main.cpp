// crane-scenario: runs a scenario file (config/scenarios/*.yaml) in simulated
// time with SafetyCycle and the nonlinear plant, and prints a summary:
//
//   crane-scenario --scenario FILE.yaml [--csv FILE.csv] [--plot FILE.png]
//
// stdout: {"brake_time_s", "brake_velocity_mps", "zone_length_m",
// "stop_position_m", "min_clearance_m", "collision", "max_swing_rad",
// "max_swing_braking_rad", "stop_time_s"} (null where not applicable).
// stderr: the supervisor's events, one per line.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "craned/safety/offline/scenario.hpp"

namespace {

using namespace craned::safety;

void plot(const ScenarioSpec& spec, const ScenarioResult& r, const std::string& png) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("crane-scenario-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string data = (dir / "trace.csv").string();
  std::ofstream(data) << trace_csv(r);
  // Obstacle faces over time.
  const std::string obst = (dir / "obstacles.dat").string();
  {
    std::ofstream o(obst);
    for (const craned::world::Obstacle& ob : spec.world.obstacles) {
      for (const TraceRow& row : r.trace) {
        if (ob.present_at(row.t_s, kScenarioTimeTolerance_s)) {
          o << row.t_s << "," << ob.x_near_at(row.t_s) << "\n";
        }
      }
      o << "\n\n";
    }
  }
  const double tb = r.summary.brake_time_s;
  std::ofstream gp(dir / "plot.gp");
  gp << "set terminal pngcairo size 800,800 font \",9\"\nset output '" << png << "'\n"
     << "set datafile separator ','\nset datafile missing 'nan'\nset grid\nset key left top\n"
     << "set multiplot layout 4,1 title \"" << spec.name << " (normal " << spec.normal_kind
     << ", braking " << spec.braking_kind << ", " << to_string(spec.safety.safe_distance.model)
     << " predictor)\"\n";
  if (std::isfinite(tb)) {
    gp << "set arrow 1 from " << tb << ", graph 0 to " << tb << ", graph 1 nohead dt 2 lc 'gray'\n";
  }
  gp << "set key below\nset ylabel 'position (m)'\n"
     << "plot '" << data << "' using 1:2 with lines lw 2 title 'trolley x', "
     << "'' using 1:14 with lines title 'payload front edge x + l sin(theta) + w(1+K)/2', "
     << "'" << obst << "' using 1:2 with lines lw 2 lc 'red' title 'obstacle' \n"
     << "set key inside right top opaque\nset ylabel 'velocity (m/s)'\n"
     << "plot '" << data << "' using 1:3 with lines lw 2 title 'trolley v'\n"
     << "set ylabel 'swing (rad)'\nset yrange [-0.025:0.025]\n"
     << "plot '" << data
     << "' using 1:4 with lines lw 2 title 'theta', 0.02 dt 2 lc 'red' title 'swing limit', -0.02 "
        "dt 2 lc 'red' notitle\n"
     << "set autoscale y\nset ylabel 'distance (m)'\nset xlabel 't (s)'\n"
     << "plot '" << data << "' using 1:8 with lines lw 2 title 'danger zone length L', "
     << "'' using 1:10 with lines title 'obstacle distance d (filtered)'\n"
     << "unset multiplot\n";
  gp.close();
  const std::string cmd = "gnuplot '" + (dir / "plot.gp").string() + "'";
  const int rc = std::system(cmd.c_str());
  fs::remove_all(dir);
  if (rc != 0) {
    std::cerr << "crane-scenario: gnuplot failed (exit status " << rc << ") writing " << png
              << "\n";
    std::exit(2);
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crane-scenario: closed-loop scenario with the safety supervisor"};
  std::string scenario_file, csv_file, plot_file;
  app.add_option("--scenario", scenario_file, "scenario file (config/scenarios/*.yaml)")
      ->required();
  app.add_option("--csv", csv_file, "write the trace as CSV");
  app.add_option("--plot", plot_file, "PNG of position, velocity, swing and zone against time");
  CLI11_PARSE(app, argc, argv);
  try {
    const ScenarioSpec spec = load_scenario(scenario_file);
    const ScenarioResult r = run_scenario(spec);
    for (const Event& e : r.events) {
      char line[200];
      std::snprintf(line, sizeof line, "t=%.2f %s %s->%s %s value=%.4g value2=%.4g\n", e.t_s,
                    to_string(e.type), to_string(e.from), to_string(e.to),
                    e.type == EventType::kCommandRejected ? to_string(e.command) : "", e.value,
                    e.value2);
      std::cerr << line;
    }
    if (!csv_file.empty()) {
      std::ofstream out(csv_file);
      out << trace_csv(r);
      if (!out) {
        std::cerr << "crane-scenario: cannot write " << csv_file << "\n";
        return 2;
      }
    }
    if (!plot_file.empty()) plot(spec, r, plot_file);
    std::cout << summary_json(r.summary) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "crane-scenario: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
