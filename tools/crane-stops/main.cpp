// crane-stops: lists the stop-performance monitor's history (issue 13,
// docs/safe-distance.md "The stop-performance monitor"): every real braking
// with the reach predicted at the decision and the reach observed, the
// region margins the short stops widened, and the operator's resets.
//
//   crane-stops [--history FILE] [--json] [--plot FILE.png]
//
// --json prints the history as one object: {"model_sha256", "region_margin_m",
// "region_stop_time_margin_s",
// "stops": [{t_s, v_mps, theta_rad, theta_dot_radps, region, predicted_reach_m,
// observed_reach_m, stop_time_s, short, shortfall_m, region_margin_m,
// predicted_stop_time_s, late, stop_time_excess_s, region_stop_time_margin_s}],
// "resets": [{wall_time, by, region_margin_m, region_stop_time_margin_s}]}
// (predicted_stop_time_s and stop_time_excess_s null for a stop of a format-1
// history, not judged on time). --plot draws predicted
// against observed reach (gnuplot) with the line where they are equal: a
// point below it is a short stop. Exit 0, 1 when the file cannot be read or
// is malformed (the message names the field), 2 for a usage error.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "craned/json/json.hpp"
#include "craned/safety/offline/stop_monitor.hpp"
#include "craned/tools/cli.hpp"

namespace {

using craned::json::Json;
using craned::json::number;
using craned::safety::StopHistory;

Json history_json(const StopHistory& h) {
  Json j;
  j["model_sha256"] = h.model_sha256;
  Json m = Json::array();
  for (double v : h.region_margin_m) m.push_back(number(v));
  j["region_margin_m"] = m;
  Json t = Json::array();
  for (double v : h.region_stop_time_margin_s) t.push_back(number(v));
  j["region_stop_time_margin_s"] = t;
  Json stops = Json::array();
  for (const auto& e : h.stops) {
    stops.push_back(
        {{"t_s", number(e.record.decision_t_s)},
         {"v_mps", number(e.record.v_mps)},
         {"theta_rad", number(e.record.theta_rad)},
         {"theta_dot_radps", number(e.record.theta_dot_radps)},
         {"region", e.record.region},
         {"predicted_reach_m", number(e.record.predicted_reach_m)},
         {"observed_reach_m", number(e.record.observed_reach_m)},
         {"stop_time_s", number(e.record.stop_time_s)},
         {"short", e.verdict.short_stop},
         {"shortfall_m", number(e.verdict.shortfall_m)},
         {"region_margin_m", number(e.verdict.region_margin_m)},
         {"predicted_stop_time_s",
          e.verdict.stop_time_judged ? number(e.record.predicted_stop_time_s) : Json(nullptr)},
         {"late", e.verdict.late_stop},
         {"stop_time_excess_s",
          e.verdict.stop_time_judged ? number(e.verdict.stop_time_excess_s) : Json(nullptr)},
         {"region_stop_time_margin_s", number(e.verdict.region_stop_time_margin_s)}});
  }
  j["stops"] = stops;
  Json resets = Json::array();
  for (const auto& r : h.resets) {
    Json rm = Json::array();
    for (double v : r.region_margin_m) rm.push_back(number(v));
    Json rt = Json::array();
    for (double v : r.region_stop_time_margin_s) rt.push_back(number(v));
    resets.push_back({{"wall_time", r.wall_time},
                      {"by", r.by},
                      {"region_margin_m", rm},
                      {"region_stop_time_margin_s", rt}});
  }
  j["resets"] = resets;
  return j;
}

int plot(const StopHistory& h, const std::string& png) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("crane-stops-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  double top = 0.01;
  {
    std::ofstream ok(dir / "long.dat"), bad(dir / "short.dat");
    for (const auto& e : h.stops) {
      (e.verdict.short_stop ? bad : ok)
          << e.record.predicted_reach_m << " " << e.record.observed_reach_m << "\n";
      top = std::max({top, e.record.predicted_reach_m, e.record.observed_reach_m});
    }
    // gnuplot refuses an empty file: one point outside the range.
    ok << "-1 -1\n";
    bad << "-1 -1\n";
  }
  std::ofstream gp(dir / "plot.gp");
  gp << "set terminal pngcairo size 800,700\nset output '" << png << "'\n"
     << "set title 'stop-performance monitor: " << h.stops.size() << " stops, " << h.resets.size()
     << " resets'\n"
     << "set xlabel 'predicted reach at the decision (m)'\n"
     << "set ylabel 'observed reach (m)'\nset grid\nset key left top\n"
     << "set xrange [0:" << 1.1 * top << "]\nset yrange [0:" << 1.1 * top << "]\n"
     << "plot x with lines lc 'gray' title 'observed = predicted', '" << (dir / "long.dat").string()
     << "' with points pt 7 lc 'blue' title 'stops within the prediction', '"
     << (dir / "short.dat").string() << "' with points pt 5 ps 1.5 lc 'red' title 'short stops'\n";
  gp.close();
  const int rc = std::system(("gnuplot '" + (dir / "plot.gp").string() + "'").c_str());
  fs::remove_all(dir);
  if (rc != 0) {
    std::cerr << "crane-stops: gnuplot failed (exit status " << rc << ") writing " << png << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crane-stops: the stop-performance monitor's history (predicted vs observed reach)"};
  std::string file = "/var/lib/craned/stop-history.json", png;
  bool as_json = false;
  app.add_option("--history", file, "the monitor's history file (craned's state directory)");
  app.add_flag("--json", as_json, "print the history as JSON");
  app.add_option("--plot", png, "PNG of predicted against observed reach");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  StopHistory h;
  try {
    h = craned::safety::read_stop_history(file);
  } catch (const std::exception& e) {
    std::cerr << "crane-stops: " << e.what() << "\n";
    return 1;
  }
  if (as_json) {
    std::cout << craned::json::dump(history_json(h)) << "\n";
  } else {
    std::printf("model %s, %zu stops, %zu resets\n", h.model_sha256.c_str(), h.stops.size(),
                h.resets.size());
    std::printf("%10s %8s %9s %11s %6s %10s %10s %10s %6s %8s %8s %6s\n", "t_s", "v_mps",
                "theta_rad", "theta_dot", "region", "predicted", "observed", "shortfall", "short",
                "t_pred", "t_obs", "late");
    for (const auto& e : h.stops) {
      char pred[16] = "-";
      if (e.verdict.stop_time_judged)
        std::snprintf(pred, sizeof pred, "%.2f", e.record.predicted_stop_time_s);
      std::printf("%10.2f %8.4f %9.4f %11.4f %6d %10.4f %10.4f %10.4f %6s %8s %8.2f %6s\n",
                  e.record.decision_t_s, e.record.v_mps, e.record.theta_rad,
                  e.record.theta_dot_radps, e.record.region, e.record.predicted_reach_m,
                  e.record.observed_reach_m, e.verdict.shortfall_m,
                  e.verdict.short_stop ? "SHORT" : "ok", pred, e.record.stop_time_s,
                  !e.verdict.stop_time_judged ? "-"
                  : e.verdict.late_stop       ? "LATE"
                                              : "ok");
    }
    for (std::size_t r = 0; r < h.region_margin_m.size(); ++r) {
      if (h.region_margin_m[r] > 0.0) {
        std::printf("region %zu widened by %.4f m\n", r, h.region_margin_m[r]);
      }
      if (h.region_stop_time_margin_s[r] > 0.0) {
        std::printf("region %zu stop time widened by %.2f s\n", r, h.region_stop_time_margin_s[r]);
      }
    }
    for (const auto& r : h.resets)
      std::printf("reset at %s by %s\n", r.wall_time.c_str(), r.by.c_str());
  }
  return png.empty() ? 0 : plot(h, png);
}
