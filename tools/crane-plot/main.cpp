// crane-plot: the four-panel plot of a craned run from its CSV log
// (craned --log FILE; the columns are the cycle record's field names,
// craned/records/cycle_fields.hpp), through the tools' one plotting module
// (craned/tools/plot.hpp): position with the perceived obstacle face and the
// target, velocity, swing against its limit, the danger zone against the
// obstacle distance; the braking decision marked on every panel.
//
//   crane-plot --csv run.csv --png run.png [--title T] [--theta-max RAD]
//
// Exit status: 0 the PNG was written; 2 bad arguments, a CSV without the
// needed columns or rows, or gnuplot failed.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "craned/tools/cli.hpp"
#include "craned/tools/plot.hpp"

namespace {

using craned::plotting::Curve;
using craned::plotting::Figure;
using craned::plotting::HLine;
using craned::plotting::Panel;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

double parse(const std::string& s) {
  if (s == "true") return 1.0;
  if (s == "false") return 0.0;
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    return used == s.size() ? v : std::nan("");
  } catch (const std::exception&) {
    return std::nan("");  // "nan", a mode name: not a number
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crane-plot: the four-panel plot of a craned run from its CSV log (craned --log)"};
  std::string csv, png, title = "craned run";
  double theta_max = 0.02;
  app.add_option("--csv", csv, "craned's CSV log (--log)")->required()->check(CLI::ExistingFile);
  app.add_option("--png", png, "the PNG to write")->required();
  app.add_option("--title", title, "the figure's title")->capture_default_str();
  app.add_option("--theta-max", theta_max, "the swing limit drawn, rad (crane.theta_max_rad)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  craned::tools::add_standard_flags(app, "crane-plot",
                                    {{0, "the PNG was written"},
                                     {2,
                                      "bad arguments, a CSV without the needed columns or "
                                      "rows, or gnuplot failed"}});
  CRANED_TOOL_PARSE(app, argc, argv);

  std::ifstream in(csv);
  std::string line;
  if (!std::getline(in, line)) craned::tools::usage_error("crane-plot", csv + ": empty file");
  const std::vector<std::string> header = split(line);
  std::map<std::string, std::vector<double>> col;
  for (const std::string& h : header) col[h];
  for (const char* need : {"t_s", "x_m", "v_mps", "theta_rad", "zone_length_m", "obstacle_present",
                           "obstacle_distance_m", "has_target", "target_m", "braking_started"}) {
    if (col.count(need) == 0) {
      craned::tools::usage_error("crane-plot",
                                 csv + ": no column " + need + " (is it craned's --log?)");
    }
  }
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    for (std::size_t i = 0; i < header.size(); ++i) {
      col[header[i]].push_back(i < cells.size() ? parse(cells[i]) : std::nan(""));
    }
  }
  const std::vector<double>& t = col["t_s"];
  if (t.empty()) craned::tools::usage_error("crane-plot", csv + ": no rows");
  std::vector<double> face(t.size()), distance(t.size()), target(t.size());
  double brake_t = std::nan("");
  for (std::size_t i = 0; i < t.size(); ++i) {
    const bool seen = col["obstacle_present"][i] == 1.0;
    distance[i] = seen ? col["obstacle_distance_m"][i] : std::nan("");
    face[i] = seen ? col["x_m"][i] + distance[i] : std::nan("");
    target[i] = col["has_target"][i] == 1.0 ? col["target_m"][i] : std::nan("");
    if (std::isnan(brake_t) && col["braking_started"][i] == 1.0) brake_t = t[i];
  }
  Figure f;
  f.title = title;
  f.marker_x = brake_t;
  f.panels.push_back(Panel{"position (m)",
                           {Curve{"trolley x (measured)", t, col["x_m"], "lines lw 2 lc 'blue'"},
                            Curve{"obstacle face (perceived)", t, face, "lines lw 2 lc 'red'"},
                            Curve{"target", t, target, "lines dt 3 lw 2 lc 'dark-green'"}},
                           {}});
  f.panels.push_back(
      Panel{"velocity (m/s)", {Curve{"v (drive)", t, col["v_mps"], "lines lw 2 lc 'blue'"}}, {}});
  f.panels.push_back(Panel{"swing (rad)",
                           {Curve{"theta (observer)", t, col["theta_rad"], "lines lw 2 lc 'blue'"}},
                           {HLine{theta_max, "swing limit", "lines dt 2 lw 1.5 lc 'red'"},
                            HLine{-theta_max, "", "lines dt 2 lw 1.5 lc 'red'"}}});
  f.panels.push_back(
      Panel{"distance (m)",
            {Curve{"danger zone length L", t, col["zone_length_m"], "lines lw 2 lc 'orange'"},
             Curve{"obstacle distance d", t, distance, "lines lw 2 lc 'red'"}},
            {}});
  try {
    craned::plotting::render_png(f, png);
  } catch (const std::exception& e) {
    craned::tools::usage_error("crane-plot", e.what());
  }
  return 0;
}
