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
#include "craned/tools/cli.hpp"
#include "craned/tools/plot.hpp"

namespace {

using namespace craned::safety;

// Fig. 6/7 of the paper: position (trolley, payload front edge, obstacle
// faces, target), velocity, swing against its limit, zone against distance;
// the braking decision marked (the tools' one plotting module).
void plot(const ScenarioSpec& spec, const ScenarioResult& r, const std::string& png) {
  using craned::plotting::Curve;
  using craned::plotting::Figure;
  using craned::plotting::HLine;
  using craned::plotting::Panel;
  std::vector<double> t, x, v, theta, front, zone, distance;
  for (const TraceRow& row : r.trace) {
    t.push_back(row.t_s);
    x.push_back(row.state[craned::kX]);
    v.push_back(row.state[craned::kV]);
    theta.push_back(row.state[craned::kTheta]);
    front.push_back(row.payload_front_m);
    zone.push_back(row.zone_length_m);
    distance.push_back(row.obstacle_present ? row.obstacle_distance_m : std::nan(""));
  }
  Figure f;
  f.title = spec.name + " (normal " + spec.normal_kind + ", braking " + spec.braking_kind + ", " +
            to_string(spec.safety.safe_distance.model) + " predictor)";
  f.marker_x = r.summary.brake_time_s;
  Panel position{"position (m)",
                 {Curve{"trolley x", t, x, "lines lw 2 lc 'blue'"},
                  Curve{"payload front, x + l sin(theta) + w(1+K)/2", t, front,
                        "lines lw 1.5 lc 'dark-cyan'"}},
                 {HLine{spec.target_m, "target", "lines dt 3 lw 2 lc 'dark-green'"}}};
  for (const craned::world::Obstacle& ob : spec.world.obstacles) {
    Curve face{"obstacle face", {}, {}, "lines lw 2 lc 'red'"};
    for (const TraceRow& row : r.trace) {
      face.x.push_back(row.t_s);
      face.y.push_back(ob.present_at(row.t_s, kScenarioTimeTolerance_s) ? ob.x_near_at(row.t_s)
                                                                        : std::nan(""));
    }
    position.curves.push_back(std::move(face));
  }
  f.panels.push_back(std::move(position));
  f.panels.push_back(
      Panel{"velocity (m/s)", {Curve{"trolley v", t, v, "lines lw 2 lc 'blue'"}}, {}});
  const double theta_max = craned::load_crane_params(spec.crane_config).theta_max_rad;
  f.panels.push_back(Panel{"swing (rad)",
                           {Curve{"theta", t, theta, "lines lw 2 lc 'blue'"}},
                           {HLine{theta_max, "swing limit", "lines dt 2 lw 1.5 lc 'red'"},
                            HLine{-theta_max, "", "lines dt 2 lw 1.5 lc 'red'"}}});
  f.panels.push_back(
      Panel{"distance (m)",
            {Curve{"danger zone length L", t, zone, "lines lw 2 lc 'orange'"},
             Curve{"obstacle distance d (filtered)", t, distance, "lines lw 2 lc 'red'"}},
            {}});
  try {
    craned::plotting::render_png(f, png);
  } catch (const std::exception& e) {
    std::cerr << "crane-scenario: " << e.what() << "\n";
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
  craned::tools::add_standard_flags(
      app, "crane-scenario",
      {{0, "the scenario ran (also with a collision: see the summary's collision key)"},
       {2, "bad arguments, scenario file or output file"}});
  CRANED_TOOL_PARSE(app, argc, argv);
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
