#include "craned/recording/replay.hpp"

#include <stdlib.h>
#include <yaml-cpp/yaml.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "craned/daemon/control_loop.hpp"
#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/dds/participant.hpp"
#include "craned/drivers/replay/replay_drivers.hpp"
#include "craned/record/mcap.hpp"
#include "craned/recording/daemon_recorder.hpp"

namespace craned::recording {

namespace fs = std::filesystem;
using daemon::TimeNs;

namespace {

struct Message {
  TimeNs t = 0;
  std::string json;
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReplayInputError(path + ": cannot be read");
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

/// A folder of its own, removed at the end.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "crane-replay-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("cannot create a temp folder");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

std::string absolute_from(const std::string& base_dir, const std::string& p) {
  const fs::path path(p);
  if (path.is_absolute() || base_dir.empty()) return fs::absolute(path).string();
  return (fs::path(base_dir) / path).lexically_normal().string();
}

YAML::Node replay_driver(const std::string& file) {
  YAML::Node d(YAML::NodeType::Map);
  d["type"] = "replay";
  d["parameters"]["file"] = file;
  return d;
}

/// The configuration text with the drivers replaced by replay drivers on
/// `recording`, the crane file and model at absolute paths, and nothing that
/// would reach outside the rerun (world, DDS files, stop monitor, metrics,
/// recording).
std::string replay_config(const std::string& text, const std::string& base_dir,
                          const std::string& crane_file, const std::string& model_file,
                          const std::string& dds_xml, const std::string& recording) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ReplayInputError(std::string("the configuration is not YAML: ") + e.what());
  }
  if (!root.IsMap() || !root["drivers"] || !root["drivers"].IsMap()) {
    throw ReplayInputError("the configuration has no drivers: section");
  }
  root["crane_config"] = crane_file.empty()
                             ? absolute_from(base_dir, root["crane_config"].as<std::string>(""))
                             : crane_file;
  if (root["safe_distance"] && root["safe_distance"].IsMap()) {
    root["safe_distance"]["file"] =
        model_file.empty()
            ? absolute_from(base_dir, root["safe_distance"]["file"].as<std::string>(""))
            : model_file;
  }
  for (const char* key : {"world", "stop_monitor", "metrics", "record"}) root.remove(key);
  if (root["dds"] && root["dds"].IsMap()) {
    root["dds"]["config_file"] = dds_xml;
    root["dds"].remove("security");
  }
  YAML::Node drivers = root["drivers"];
  drivers["swing_sensor"] = replay_driver(recording);
  drivers["trolley_drive"] = replay_driver(recording);
  if (drivers["range_scanners"] && drivers["range_scanners"].IsSequence()) {
    for (YAML::Node scanner : drivers["range_scanners"]) {
      scanner.remove("plugin");
      scanner["type"] = "replay";
      YAML::Node p(YAML::NodeType::Map);
      p["file"] = recording;
      if (scanner["name"]) p["scanner"] = scanner["name"];
      scanner["parameters"] = p;
    }
  }
  YAML::Emitter e;
  e << root;
  return e.c_str();
}

std::string dump(const nlohmann::json& j) {
  return j.dump();
}

bool braking_started(const nlohmann::json& j) {
  const auto it = j.find("braking_started");
  return it != j.end() && it->is_boolean() && it->get<bool>();
}

double number(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nan("");
  return it->get<double>();
}

}  // namespace

bool replay_ignores_field(const std::string& name) {
  static const char* const kIgnored[] = {
      "latency_us", "exec_us",  "solve_us",   "command_us",     "has_truth",
      "world_t_s",  "true_x_m", "true_v_mps", "true_theta_rad", "true_theta_dot_radps"};
  for (const char* k : kIgnored) {
    if (name == k) return true;
  }
  return false;
}

ReplayResult replay(const std::string& file, const std::string& config_file) {
  ReplayResult res;
  res.file = file;
  res.config = config_file.empty() ? "recorded" : config_file;
  if (!fs::is_regular_file(file)) throw ReplayInputError(file + ": no such recording");

  // 1. The recording, up front.
  std::map<std::string, std::string> attachments;
  std::vector<Message> cycles, commands, margins;
  std::optional<TimeNs> epoch;
  std::optional<TimeNs> shutdown_at;
  try {
    const auto reader = record::mcap::McapReader::open(file);
    for (const auto& ai : reader.attachment_indexes()) {
      const auto a = reader.read_attachment(ai);
      attachments[a.name] = std::string(a.data.begin(), a.data.end());
    }
    reader.for_each_message([&](const record::mcap::MessageView& m) {
      const std::string& topic = m.channel->topic;
      const auto t = static_cast<TimeNs>(m.log_time);
      auto text = [&] {
        return std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size());
      };
      if (topic == kCycleTopic) {
        cycles.push_back({t, text()});
      } else if (topic == kDdsCommandTopic) {
        commands.push_back({t, text()});
      } else if (topic == kStopMarginTopic) {
        margins.push_back({t, text()});
      } else if (topic == kLoopTopic) {
        const nlohmann::json j = nlohmann::json::parse(text());
        if (j.value("kind", "") == "start" && !epoch) epoch = j.at("epoch_ns").get<TimeNs>();
        if (j.value("kind", "") == "shutdown" && !shutdown_at) shutdown_at = t;
      }
    });
  } catch (const record::mcap::McapError& e) {
    throw ReplayInputError(file + ": not a complete MCAP recording (" + e.what() + ")");
  } catch (const nlohmann::json::exception& e) {
    throw ReplayInputError(file +
                           ": a /craned/loop message is not what craned writes: " + e.what());
  }
  if (cycles.empty()) {
    throw ReplayInputError(file + ": no cycle records (" + kCycleTopic +
                           "): not a recording of craned --record");
  }
  if (!epoch) throw ReplayInputError(file + ": no loop start on " + kLoopTopic);
  res.cycles_recorded = cycles.size();

  // 2. The configuration: the recorded one (its attachments) or config_file.
  TempDir tmp;
  std::string text, base_dir, crane_file, model_file;
  if (config_file.empty()) {
    for (const char* name : {kConfigAttachment, kCraneAttachment, kModelAttachment}) {
      if (attachments.count(name) == 0) {
        throw ReplayInputError(file + ": no attachment " + name +
                               " (the recorded configuration); give --config FILE");
      }
    }
    text = attachments[kConfigAttachment];
    crane_file = tmp.file("crane.yaml");
    model_file = tmp.file("safe-distance.yaml");
    std::ofstream(crane_file, std::ios::binary) << attachments[kCraneAttachment];
    std::ofstream(model_file, std::ios::binary) << attachments[kModelAttachment];
  } else {
    text = read_text(config_file);
    base_dir = fs::absolute(config_file).parent_path().string();
  }
  const std::string dds_xml = tmp.file("cyclonedds.xml");
  std::ofstream(dds_xml) << dds::loopback_config_xml();
  const std::string replay_file = tmp.file("craned-replay.yaml");
  std::ofstream(replay_file) << replay_config(text, base_dir, crane_file, model_file, dds_xml,
                                              fs::absolute(file).string());
  daemon::DaemonConfig config;
  daemon::DaemonSystem system;
  try {
    config = daemon::load_daemon_config(replay_file);
    system = daemon::build_system(config);
  } catch (const std::exception& e) {
    throw ReplayInputError(std::string("configuration (") + res.config + "): " + e.what());
  }

  // 3. The loop on the replay drivers, activated at the recorded epoch.
  std::vector<drivers::Driver*> all = {system.swing_sensor.get()};
  for (auto& s : system.range_scanners) all.push_back(s.get());
  all.push_back(system.trolley_drive.get());
  for (drivers::Driver* d : all) {
    const drivers::Result r = d->activate(*epoch);
    if (!r.ok) throw ReplayInputError("replay driver: " + r.message);
  }
  auto channels = std::make_unique<dds::RtChannels>();
  auto telemetry = std::make_unique<daemon::TelemetryQueue>();
  daemon::ControlLoop loop(config, system, *channels, *telemetry);
  loop.start(*epoch);

  const auto wall_start = std::chrono::steady_clock::now();
  std::size_t next_command = 0, next_margin = 0;
  std::string replayed_text;
  bool shutdown_sent = false;
  std::string mode_recorded, mode_replayed;
  for (std::size_t i = 0; i < cycles.size(); ++i) {
    const TimeNs now = cycles[i].t;
    // The inputs the recorded cycle took, into the queues it takes them from.
    for (; next_command < commands.size() && commands[next_command].t <= now; ++next_command) {
      dds::CommandRecord c;
      try {
        c = read_command_json(commands[next_command].json);
      } catch (const std::exception& e) {
        throw ReplayInputError(file + ": DDS command " + std::to_string(next_command) + ": " +
                               e.what());
      }
      if (!channels->stops.try_push(c)) {
        throw ReplayInputError(file + ": more commands in one cycle than the loop's queue holds");
      }
    }
    for (; next_margin < margins.size() && margins[next_margin].t <= now; ++next_margin) {
      const nlohmann::json j = nlohmann::json::parse(margins[next_margin].json);
      daemon::MarginUpdate u;
      u.region = j.at("region").get<int>();
      u.margin_m = drivers::replay::json_double(j, "margin_m");
      u.stop_time_margin_s = drivers::replay::json_double(j, "stop_time_margin_s");
      u.reset_generation = j.at("reset_generation").get<std::uint64_t>();
      (void)loop.stop_channels().margins.try_push(u);
    }
    if (shutdown_at && !shutdown_sent && *shutdown_at <= now) {
      loop.request_shutdown();
      shutdown_sent = true;
    }
    const bool running = loop.step(now, 0);
    ++res.cycles_replayed;
    daemon::CycleRecord rec;
    bool have = false;
    while (telemetry->try_pop(rec)) have = true;
    dds::EventRecord e;
    while (channels->events.try_pop(e)) {
    }
    dds::StateRecord st;
    while (channels->state.try_pop(st)) {
    }
    daemon::StopItem item;
    while (loop.stop_channels().items.try_pop(item)) {
    }
    if (!have) throw std::logic_error("crane-replay: the loop gave no cycle record");
    replayed_text.clear();
    record::JsonWriter w(replayed_text);
    write_cycle_json(rec, w);
    const nlohmann::json a = nlohmann::json::parse(cycles[i].json);
    const nlohmann::json b = nlohmann::json::parse(replayed_text);
    std::vector<FieldDifference> diffs;
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (replay_ignores_field(it.key())) continue;
      const auto jt = b.find(it.key());
      const std::string replayed = jt == b.end() ? "(missing)" : dump(*jt);
      if (dump(it.value()) != replayed) diffs.push_back({it.key(), dump(it.value()), replayed});
    }
    const auto cycle_no = a.value("cycle", static_cast<std::uint64_t>(i));
    const double t_s = number(a, "t_s");
    if (!diffs.empty()) {
      ++res.cycles_differing;
      if (!res.first_divergent_cycle) {
        res.first_divergent_cycle = cycle_no;
        res.first_divergent_t_s = t_s;
        res.first_differences = diffs;
      }
    }
    const std::string ma = a.value("mode", ""), mb = b.value("mode", "");
    if (ma != mode_recorded) res.modes_recorded.push_back({cycle_no, t_s, mode_recorded = ma});
    if (mb != mode_replayed) res.modes_replayed.push_back({cycle_no, t_s, mode_replayed = mb});
    if (!res.brake_decision_t_s_recorded && braking_started(a)) {
      res.brake_decision_t_s_recorded = t_s;
    }
    if (!res.brake_decision_t_s_replayed && braking_started(b)) {
      res.brake_decision_t_s_replayed = t_s;
    }
    const double fa = number(a, "force_n"), fb = number(b, "force_n");
    const double df = std::abs(fa - fb);
    if (std::isfinite(df) && df > res.max_force_difference_n) {
      res.max_force_difference_n = df;
      res.max_force_difference_cycle = cycle_no;
    }
    res.t_s.push_back(t_s);
    res.x_recorded.push_back(number(a, "x_m"));
    res.x_replayed.push_back(number(b, "x_m"));
    res.v_recorded.push_back(number(a, "v_mps"));
    res.v_replayed.push_back(number(b, "v_mps"));
    res.theta_recorded.push_back(number(a, "theta_rad"));
    res.theta_replayed.push_back(number(b, "theta_rad"));
    res.force_recorded.push_back(fa);
    res.force_replayed.push_back(fb);
    if (!running) break;  // the replayed loop ended its shutdown sequence
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  for (drivers::Driver* d : all) d->deactivate(cycles.back().t);

  // The drive calls: the ones the recorded loop made, and the replayed.
  if (const auto* drive =
          dynamic_cast<const drivers::replay::ReplayTrolleyDrive*>(system.trolley_drive.get())) {
    const auto& rec = drive->recorded_commands();
    const auto& got = drive->captured();
    res.drive_commands_recorded = rec.size();
    res.drive_commands_replayed = got.size();
    bool same = rec.size() == got.size() && drive->captured_dropped() == 0;
    for (std::size_t i = 0; same && i < rec.size(); ++i) {
      same = rec[i].first == got[i].first && rec[i].second.kind == got[i].second.kind &&
             std::bit_cast<std::uint64_t>(rec[i].second.value) ==
                 std::bit_cast<std::uint64_t>(got[i].second.value);
    }
    res.drive_commands_identical = same;
  }
  res.identical = res.cycles_differing == 0 && res.cycles_replayed == res.cycles_recorded &&
                  res.drive_commands_identical;
  return res;
}

std::string replay_json(const ReplayResult& r) {
  using J = nlohmann::ordered_json;
  auto opt = [](const auto& o) { return o ? J(*o) : J(); };
  J j;
  j["file"] = r.file;
  j["config"] = r.config;
  j["identical"] = r.identical;
  j["cycles_recorded"] = r.cycles_recorded;
  j["cycles_replayed"] = r.cycles_replayed;
  j["cycles_differing"] = r.cycles_differing;
  j["first_divergent_cycle"] = opt(r.first_divergent_cycle);
  j["first_divergent_t_s"] = opt(r.first_divergent_t_s);
  J diffs = J::array();
  for (const auto& d : r.first_differences) {
    diffs.push_back({{"field", d.field}, {"recorded", d.recorded}, {"replayed", d.replayed}});
  }
  j["first_differences"] = diffs;
  auto modes = [](const std::vector<ModeChange>& v) {
    J a = J::array();
    for (const auto& m : v) a.push_back({{"cycle", m.cycle}, {"t_s", m.t_s}, {"mode", m.mode}});
    return a;
  };
  j["modes_recorded"] = modes(r.modes_recorded);
  j["modes_replayed"] = modes(r.modes_replayed);
  j["brake_decision_t_s_recorded"] = opt(r.brake_decision_t_s_recorded);
  j["brake_decision_t_s_replayed"] = opt(r.brake_decision_t_s_replayed);
  j["max_force_difference_n"] = r.max_force_difference_n;
  j["max_force_difference_cycle"] = opt(r.max_force_difference_cycle);
  j["drive_commands_identical"] = r.drive_commands_identical;
  j["drive_commands_recorded"] = r.drive_commands_recorded;
  j["drive_commands_replayed"] = r.drive_commands_replayed;
  j["wall_s"] = r.wall_s;
  return j.dump();
}

}  // namespace craned::recording
