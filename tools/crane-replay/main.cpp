// crane-replay: reruns a recording (craned --record) through this build's
// control loop as fast as the CPU allows and compares it cycle by cycle with
// what was recorded (craned/recording/replay.hpp; docs/replay.md):
//
//   crane-replay FILE.mcap [--config FILE] [--json] [--plot FILE.png]
//
// Without --config the recorded configuration (attached to the file, with
// its crane file and learned model) is used: the same build gives the same
// decisions bit for bit. With --config another configuration answers "what
// would this one have done on that run" (the drive feedback stays the
// recorded one: the replay is open loop).
//
// Exit status: 0 identical, 1 they differ, 2 bad input (a file that is not a
// complete recording, a configuration that does not fit it, bad arguments).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "craned/recording/replay.hpp"
#include "craned/tools/cli.hpp"
#include "craned/tools/plot.hpp"

namespace {

using craned::recording::ReplayResult;

void print_text(const ReplayResult& r) {
  std::printf("%s (%s configuration): %llu cycles recorded, %llu replayed in %.2f s\n",
              r.file.c_str(), r.config.c_str(), static_cast<unsigned long long>(r.cycles_recorded),
              static_cast<unsigned long long>(r.cycles_replayed), r.wall_s);
  if (r.identical) {
    std::printf("identical: every cycle's record and every drive command bit for bit\n");
  } else if (r.first_divergent_cycle) {
    std::printf("DIFFERENT: %llu cycles differ; first at cycle %llu (t = %.3f s):\n",
                static_cast<unsigned long long>(r.cycles_differing),
                static_cast<unsigned long long>(*r.first_divergent_cycle), *r.first_divergent_t_s);
    for (const auto& d : r.first_differences) {
      std::printf("  %-28s recorded %s, replayed %s\n", d.field.c_str(), d.recorded.c_str(),
                  d.replayed.c_str());
    }
  } else {
    std::printf("DIFFERENT: the cycle records agree, but %s\n",
                r.cycles_replayed != r.cycles_recorded ? "the replayed loop ended earlier"
                                                       : "the drive commands differ");
  }
  auto modes = [](const char* what, const auto& v) {
    std::printf("modes %s:", what);
    for (const auto& m : v) std::printf(" %s@%.2f", m.mode.c_str(), m.t_s);
    std::printf("\n");
  };
  modes("recorded", r.modes_recorded);
  modes("replayed", r.modes_replayed);
  auto brake = [](const auto& o) { return o ? std::to_string(*o) + " s" : std::string("none"); };
  std::printf("brake decision: recorded %s, replayed %s\n",
              brake(r.brake_decision_t_s_recorded).c_str(),
              brake(r.brake_decision_t_s_replayed).c_str());
  std::printf("largest force difference: %.6g N%s\n", r.max_force_difference_n,
              r.max_force_difference_cycle
                  ? (" (cycle " + std::to_string(*r.max_force_difference_cycle) + ")").c_str()
                  : "");
  std::printf("drive commands: %llu recorded, %llu replayed, %s\n",
              static_cast<unsigned long long>(r.drive_commands_recorded),
              static_cast<unsigned long long>(r.drive_commands_replayed),
              r.drive_commands_identical ? "identical" : "different");
}

void plot(const ReplayResult& r, const std::string& png) {
  using namespace craned::plotting;
  Figure f;
  f.title = "crane-replay: " + r.file + " (recorded vs " + r.config + " configuration)";
  auto panel = [&](const char* label, const std::vector<double>& a, const std::vector<double>& b) {
    Panel p;
    p.ylabel = label;
    p.curves.push_back({"recorded", r.t_s, a, "lines lw 3 lc 'gray'"});
    p.curves.push_back({"replayed", r.t_s, b, "lines lw 1.5 lc 'blue'"});
    f.panels.push_back(p);
  };
  panel("x (m)", r.x_recorded, r.x_replayed);
  panel("v (m/s)", r.v_recorded, r.v_replayed);
  panel("theta (rad)", r.theta_recorded, r.theta_replayed);
  panel("force (N)", r.force_recorded, r.force_replayed);
  if (r.brake_decision_t_s_replayed) {
    f.marker_x = *r.brake_decision_t_s_replayed;
    f.marker_title = "brake decision (replayed)";
  }
  render_png(f, png);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"crane-replay: rerun a craned recording through this build's loop and compare"};
  std::string file, config, png;
  bool json = false;
  app.add_option("file", file, "the recording (craned --record FILE.mcap)")->required();
  app.add_option("--config", config,
                 "another craned configuration (its drivers are replaced by replay drivers); "
                 "default: the recorded one")
      ->check(CLI::ExistingFile);
  app.add_flag("--json", json, "print one JSON object (keys: docs/replay.md)");
  app.add_option("--plot", png, "position, speed, swing and force, recorded and replayed (PNG)");
  craned::tools::add_standard_flags(
      app, "crane-replay",
      {{0, "identical: every compared field of every cycle and every drive command"},
       {1, "they differ (the first divergent cycle and its fields are printed)"},
       {2, "bad input: not a complete recording, a configuration that does not fit it"}});
  CRANED_TOOL_PARSE(app, argc, argv);
  ReplayResult r;
  try {
    r = craned::recording::replay(file, config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-replay: %s\n", e.what());
    return 2;
  }
  if (json) {
    std::printf("%s\n", craned::recording::replay_json(r).c_str());
  } else {
    print_text(r);
  }
  if (!png.empty()) {
    try {
      plot(r, png);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "crane-replay: %s\n", e.what());
      return 2;
    }
  }
  return r.identical ? 0 : 1;
}
