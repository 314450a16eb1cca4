// record-library: (re)records the library of recordings (tests/data/recordings;
// docs/replay.md, "The library of recordings") deterministically, in
// simulated time, with this build:
//
//   record-library [--library DIR] [--out DIR] [--only NAME]... [--list]
//
// DIR/library.yaml lists the recordings: each a craned configuration (the
// library's base_config with `set:` edits), a duration, and the DDS
// commands and injected driver faults of the run, at their simulated times:
//
//   base_config: ../../../config/craned.yaml
//   recordings:
//     - name: dds-stop
//       description: a DDS STOP while the trolley moves
//       duration_s: 5.0
//       set: {world.obstacles: []}         # dotted key -> YAML value
//       commands: [{t_s: 1.5, kind: STOP}] # STOP ESTOP RESUME RESET GOTO (target_m)
//       faults: [{t_s: 2.0, driver: swing_sensor, fault: stale}]
//
// Each is run as craned --clock sim runs it (the same configuration, drivers,
// loop and recorder, craned's start-up order: drivers activated at t = 0,
// the first cycle at t = 0, the shutdown requested after duration_s, the
// drivers deactivated after the loop ended), single-threaded: a command is
// put into the loop's queue before the first cycle at or after its t_s, a
// fault injected into the simulated driver before that cycle. Nothing
// depends on the wall clock or on thread timing, so recording twice with the
// same build gives the same decisions bit for bit (ctest
// recording_library_reproducible). The stop-performance monitor's thread is
// not run (its margin updates reach craned's loop at a wall-clock time);
// the recording says so in its metadata (recorded_by).
//
// The configuration is written with the crane file, the model and the DDS
// file beside it under their own names, so the attached craned.yaml does not
// depend on the checkout's path. The model is attached at zstd level 19 and
// the chunks at 19 (the files stay small: each < 2 MB, ctest
// recording_library_size).
//
// Exit status: 0 every recording written, 1 a run failed (a driver did not
// activate), 2 bad input (library.yaml, a configuration, arguments).
//
// About 12 s per recording on the 2-core host, most of it zstd level 19
// (--zstd-level 3: under 1 s; the same decisions, larger files).
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/daemon/control_loop.hpp"
#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/drivers/sim/drive.hpp"
#include "craned/drivers/sim/encoder.hpp"
#include "craned/drivers/sim/lidar.hpp"
#include "craned/record/mcap.hpp"
#include "craned/recording/daemon_recorder.hpp"
#include "craned/tools/cli.hpp"

namespace {

namespace fs = std::filesystem;
using craned::daemon::TimeNs;
namespace dds = craned::dds;
namespace sim = craned::drivers::sim;

struct Command {
  double t_s = 0.0;
  dds::CommandKind kind = dds::CommandKind::kStop;
  double target_m = 0.0;
};

struct Fault {
  double t_s = 0.0;
  std::string driver;   // swing_sensor | range_scanner | trolley_drive
  std::string scanner;  // range_scanner: its name ("" every scanner)
  std::string fault;    // sensors: stale | invalid | none; drive: fault
  std::uint32_t code = 0;
};

struct Entry {
  std::string name, description;
  double duration_s = 0.0;
  YAML::Node set;
  std::vector<Command> commands;
  std::vector<Fault> faults;
};

struct Library {
  fs::path dir;
  fs::path base_config;
  std::vector<Entry> entries;
};

Library read_library(const fs::path& dir) {
  const std::string file = (dir / "library.yaml").string();
  craned::config::MapReader root = craned::config::MapReader::from_file(file);
  Library lib;
  lib.dir = dir;
  lib.base_config = dir / root.string("base_config");
  std::set<std::string> names;
  for (craned::config::MapReader e : root.maps("recordings")) {
    Entry en;
    en.name = e.string("name");
    if (en.name.empty() ||
        en.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-") != std::string::npos) {
      e.fail("name", "'" + en.name + "': use [a-z0-9-] (it names the file and the ctest)");
    }
    if (!names.insert(en.name).second) e.fail("name", "'" + en.name + "' twice");
    en.description = e.string("description");
    en.duration_s = e.number("duration_s", craned::config::Range::open_closed(0.0, 60.0));
    if (e.has("set")) {
      en.set = e.node("set");
      if (!en.set.IsMap()) e.fail("set", "must be a map of dotted keys to values");
    }
    if (e.has("commands")) {
      for (craned::config::MapReader c : e.maps("commands")) {
        Command cmd;
        cmd.t_s = c.number("t_s", craned::config::Range::closed(0.0, en.duration_s));
        const std::string k = c.choice("kind", {"STOP", "ESTOP", "RESUME", "RESET", "GOTO"});
        cmd.kind = k == "STOP"     ? dds::CommandKind::kStop
                   : k == "ESTOP"  ? dds::CommandKind::kEstop
                   : k == "RESUME" ? dds::CommandKind::kResume
                   : k == "RESET"  ? dds::CommandKind::kReset
                                   : dds::CommandKind::kGoto;
        if (cmd.kind == dds::CommandKind::kGoto) cmd.target_m = c.number("target_m");
        c.finish();
        en.commands.push_back(cmd);
      }
    }
    if (e.has("faults")) {
      for (craned::config::MapReader f : e.maps("faults")) {
        Fault ft;
        ft.t_s = f.number("t_s", craned::config::Range::closed(0.0, en.duration_s));
        ft.driver = f.choice("driver", {"swing_sensor", "range_scanner", "trolley_drive"});
        if (ft.driver == "trolley_drive") {
          ft.fault = f.choice("fault", {"fault"});
          ft.code = static_cast<std::uint32_t>(f.integer("code", 1, 0xFFFF));
        } else {
          ft.fault = f.choice("fault", {"stale", "invalid", "none"});
          if (ft.driver == "range_scanner") ft.scanner = f.string_or("scanner", "");
        }
        f.finish();
        en.faults.push_back(ft);
      }
    }
    e.finish();
    lib.entries.push_back(std::move(en));
  }
  root.finish();
  return lib;
}

/// `root` with `dotted` (a.b.c) set to `value`.
void set_dotted(YAML::Node root, const std::string& dotted, const YAML::Node& value) {
  std::vector<std::string> keys;
  std::stringstream ss(dotted);
  for (std::string k; std::getline(ss, k, '.');) keys.push_back(k);
  YAML::Node n = root;
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    if (!n[keys[i]] || !n[keys[i]].IsMap()) {
      throw std::runtime_error("set: " + dotted + ": " + keys[i] + " is not a map");
    }
    n.reset(n[keys[i]]);
  }
  n[keys.back()] = value;
}

/// The entry's configuration in `work`, with the files it names copied
/// beside it under their own names; returns its path.
fs::path write_config(const Library& lib, const Entry& e, const fs::path& work) {
  YAML::Node root = YAML::LoadFile(lib.base_config.string());
  for (const auto& kv : e.set) set_dotted(root, kv.first.as<std::string>(), kv.second);
  const fs::path base = lib.base_config.parent_path();
  auto localise = [&](YAML::Node parent, const char* key) {
    if (!parent || !parent[key]) return;
    const fs::path p = parent[key].as<std::string>();
    const fs::path from = p.is_absolute() ? p : base / p;
    fs::copy_file(from, work / p.filename(), fs::copy_options::overwrite_existing);
    parent[key] = p.filename().string();
  };
  localise(root, "crane_config");
  localise(root["safe_distance"], "file");
  localise(root["dds"], "config_file");
  YAML::Emitter out;
  out << root;
  const fs::path file = work / (e.name + ".yaml");
  std::ofstream(file) << "# record-library: " << e.name << ": " << e.description << "\n"
                      << out.c_str() << "\n";
  return file;
}

struct Outcome {
  std::uint64_t cycles = 0;
  std::string modes;
  std::string brake;
};

Outcome record_one(const Library& lib, const Entry& e, const fs::path& out_dir, int zstd_level) {
  const fs::path work = out_dir / (".work-" + e.name);
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path config_file = write_config(lib, e, work);
  const craned::daemon::DaemonConfig config = craned::daemon::load_daemon_config(config_file);
  craned::daemon::DaemonSystem system = craned::daemon::build_system(config);
  // The simulated drivers, for the injected faults (before the recorder wraps them).
  auto* encoder = dynamic_cast<sim::SimEncoder*>(system.swing_sensor.get());
  std::vector<std::pair<std::string, sim::SimLidar*>> lidars;
  for (std::size_t i = 0; i < system.range_scanners.size(); ++i) {
    lidars.emplace_back(config.drivers.range_scanners[i].name,
                        dynamic_cast<sim::SimLidar*>(system.range_scanners[i].get()));
  }
  auto* drive = dynamic_cast<sim::SimDrive*>(system.trolley_drive.get());
  for (const Fault& f : e.faults) {
    const bool have = f.driver == "swing_sensor"    ? encoder != nullptr
                      : f.driver == "trolley_drive" ? drive != nullptr
                                                    : !lidars.empty();
    if (!have)
      throw std::runtime_error(e.name + ": a fault of " + f.driver + " needs a sim driver");
  }

  craned::recording::RecordingSetup setup;
  setup.file = (out_dir / (e.name + ".mcap")).string();
  setup.clock = "sim";
  setup.backpressure = true;  // complete, as craned --clock sim
  setup.attachment_zstd_level = zstd_level;
  setup.chunk_zstd_level = zstd_level;
  setup.extra_metadata = {
      {"recorded_by", "record-library"}, {"library_entry", e.name}, {"description", e.description}};
  craned::recording::DaemonRecorder recorder(config, setup);
  recorder.wrap(system);
  auto channels = std::make_unique<dds::RtChannels>();
  auto telemetry = std::make_unique<craned::daemon::TelemetryQueue>();
  craned::daemon::ControlLoop loop(config, system, *channels, *telemetry);
  loop.set_tap(&recorder);
  recorder.start();

  const TimeNs period = craned::drivers::from_seconds(config.loop.period_s);
  if (system.world) system.world->start(0);
  std::vector<craned::drivers::Driver*> all = {system.swing_sensor.get()};
  for (auto& s : system.range_scanners) all.push_back(s.get());
  all.push_back(system.trolley_drive.get());
  for (craned::drivers::Driver* d : all) {
    const craned::drivers::Result r = d->activate(0);
    if (!r.ok) {
      recorder.stop();
      throw std::logic_error(e.name + ": a driver did not activate: " + r.message);
    }
  }
  loop.start(0);
  const auto max_cycles =
      static_cast<std::uint64_t>(std::llround(e.duration_s / config.loop.period_s));
  std::size_t next_command = 0, next_fault = 0;
  std::vector<Command> commands = e.commands;
  std::vector<Fault> faults = e.faults;
  std::stable_sort(commands.begin(), commands.end(),
                   [](const Command& a, const Command& b) { return a.t_s < b.t_s; });
  std::stable_sort(faults.begin(), faults.end(),
                   [](const Fault& a, const Fault& b) { return a.t_s < b.t_s; });
  Outcome out;
  std::string last_mode;
  std::uint32_t sequence = 0;
  TimeNs now = 0;
  bool shutdown = false;
  for (;; now += period) {
    for (; next_command < commands.size() &&
           craned::drivers::from_seconds(commands[next_command].t_s) <= now;
         ++next_command) {
      const Command& c = commands[next_command];
      dds::CommandRecord r;
      r.received_ns = static_cast<std::uint64_t>(now);
      r.sequence = ++sequence;
      r.kind = c.kind;
      r.target_m = c.target_m;
      dds::set_text(r.sender, "record-library");
      const bool stop = c.kind == dds::CommandKind::kStop || c.kind == dds::CommandKind::kEstop;
      if (!(stop ? channels->stops.try_push(r) : channels->commands.try_push(r))) {
        throw std::runtime_error(e.name + ": more commands in one cycle than the queue holds");
      }
    }
    for (;
         next_fault < faults.size() && craned::drivers::from_seconds(faults[next_fault].t_s) <= now;
         ++next_fault) {
      const Fault& f = faults[next_fault];
      const sim::SensorFault kind = f.fault == "stale"     ? sim::SensorFault::kStale
                                    : f.fault == "invalid" ? sim::SensorFault::kInvalid
                                                           : sim::SensorFault::kNone;
      if (f.driver == "swing_sensor") {
        encoder->inject_fault(kind);
      } else if (f.driver == "trolley_drive") {
        drive->inject_fault(now, f.code);
      } else {
        bool found = false;
        for (auto& [name, lidar] : lidars) {
          if (!f.scanner.empty() && name != f.scanner) continue;
          if (lidar == nullptr)
            throw std::runtime_error(e.name + ": scanner " + name + " is not sim");
          lidar->inject_fault(kind);
          found = true;
        }
        if (!found) throw std::runtime_error(e.name + ": no scanner named '" + f.scanner + "'");
      }
    }
    const bool running = loop.step(now, 0);
    craned::daemon::CycleRecord rec;
    while (telemetry->try_pop(rec)) {
      ++out.cycles;
      const std::string mode = craned::safety::to_string(rec.mode);
      if (mode != last_mode) {
        char at[32];
        std::snprintf(at, sizeof at, "@%.2f", rec.t_s);
        out.modes += (out.modes.empty() ? "" : " ") + mode + at;
        last_mode = mode;
      }
      if (rec.braking_started && out.brake.empty()) {
        char at[32];
        std::snprintf(at, sizeof at, "%.2f s", rec.t_s);
        out.brake = at;
      }
    }
    dds::EventRecord ev;
    while (channels->events.try_pop(ev)) {
    }
    dds::StateRecord st;
    while (channels->state.try_pop(st)) {
    }
    craned::daemon::StopItem item;
    while (loop.stop_channels().items.try_pop(item)) {
    }
    if (!running) break;
    if (!shutdown && loop.counters().cycles >= max_cycles) {
      loop.request_shutdown();
      shutdown = true;
    }
  }
  for (craned::drivers::Driver* d : all) d->deactivate(now);
  loop.set_tap(nullptr);
  recorder.stop();
  const craned::recording::RecordingStats stats = recorder.stats();
  if (!stats.error.empty() || stats.dropped != 0) {
    throw std::logic_error(e.name + ": the recording is incomplete: " + stats.error + " (" +
                           std::to_string(stats.dropped) + " dropped)");
  }
  fs::remove_all(work);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"record-library: (re)record the library of recordings, deterministically"};
  std::string library = "tests/data/recordings", out;
  std::vector<std::string> only;
  bool list = false;
  int zstd_level = 19;
  app.add_option("--library", library, "the folder with library.yaml (tests/data/recordings)");
  app.add_option("--out", out, "write the recordings here (default: the library folder)");
  app.add_option("--only", only, "record only this entry (repeatable)");
  app.add_flag("--list", list, "list the entries and exit");
  app.add_option("--zstd-level", zstd_level,
                 "zstd level of the model and the chunks (19: the library's; lower is faster, "
                 "the decisions are the same)")
      ->check(CLI::Range(1, 19));
  craned::tools::add_standard_flags(app, "record-library",
                                    {{0, "every recording written"},
                                     {1, "a run failed"},
                                     {2, "bad input: library.yaml, a configuration, arguments"}});
  CRANED_TOOL_PARSE(app, argc, argv);
  Library lib;
  try {
    lib = read_library(library);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "record-library: %s\n", e.what());
    return 2;
  }
  if (list) {
    for (const Entry& e : lib.entries) {
      std::printf("%-22s %5.1f s  %s\n", e.name.c_str(), e.duration_s, e.description.c_str());
    }
    return 0;
  }
  for (const std::string& n : only) {
    bool found = false;
    for (const Entry& e : lib.entries) found = found || e.name == n;
    if (!found) {
      std::fprintf(stderr, "record-library: --only %s: no such entry in %s/library.yaml\n",
                   n.c_str(), library.c_str());
      return 2;
    }
  }
  const fs::path out_dir = out.empty() ? fs::path(library) : fs::path(out);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  for (const Entry& e : lib.entries) {
    if (!only.empty() && std::find(only.begin(), only.end(), e.name) == only.end()) continue;
    try {
      const Outcome o = record_one(lib, e, out_dir, zstd_level);
      const auto bytes = fs::file_size(out_dir / (e.name + ".mcap"));
      std::printf("%-22s %4llu cycles  %8llu bytes  brake %-7s  %s\n", e.name.c_str(),
                  static_cast<unsigned long long>(o.cycles), static_cast<unsigned long long>(bytes),
                  o.brake.empty() ? "none" : o.brake.c_str(), o.modes.c_str());
    } catch (const craned::config::ConfigError& x) {
      std::fprintf(stderr, "record-library: %s: %s\n", e.name.c_str(), x.what());
      return 2;
    } catch (const std::logic_error& x) {
      std::fprintf(stderr, "record-library: %s\n", x.what());
      return 1;
    } catch (const std::exception& x) {
      std::fprintf(stderr, "record-library: %s: %s\n", e.name.c_str(), x.what());
      return 2;
    }
  }
  return 0;
}
