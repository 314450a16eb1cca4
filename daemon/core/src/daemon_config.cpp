#include "craned/daemon/daemon_config.hpp"

#include <arpa/inet.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "craned/controllers/crane_file.hpp"
#include "craned/controllers/factory.hpp"

namespace craned::daemon {
namespace {

using config::MapReader;
using config::Range;

TimeNs seconds_to_ns(double s) {
  return drivers::from_seconds(s);
}

// One driver entry: `r` is its mapping, `keys` the path to it from the root.
DriverSpec read_driver_entry(MapReader& r, drivers::DriverKind kind, const std::string& base_dir,
                             const std::string& document, std::vector<std::string> keys) {
  DriverSpec spec;
  spec.kind = kind;
  spec.name = drivers::to_string(kind);
  spec.source = r.source();
  spec.key_path = r.path();
  const bool has_type = r.has("type");
  const bool has_plugin = r.has("plugin");
  if (has_type == has_plugin) {
    const char* why =
        has_type ? "give either type (a built-in driver) or plugin (a shared object), not both"
                 : "needs type: <built-in driver> or plugin: <path.so>";
    if (has_type) r.fail("plugin", why);
    r.fail("name", why);  // (a line near the entry)
  }
  if (has_type) {
    spec.type = r.string("type");
    if (spec.type.empty()) r.fail("type", "must name a built-in driver");
  } else {
    const std::string path = r.string("plugin");
    if (path.empty()) r.fail("plugin", "must name a shared object (.so)");
    spec.plugin_path = safety::resolve_path(base_dir, path);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(spec.plugin_path, ec)) {
      r.fail("plugin", "'" + spec.plugin_path + "': no such file");
    }
  }
  // The driver reads its parameters itself (configure(), in build_system());
  // it gets the text and where the mapping is in it, nothing of our reader.
  spec.parameters.source = r.source();
  keys.push_back("parameters");
  spec.parameters.keys = std::move(keys);
  if (r.has("parameters")) {
    const YAML::Node parameters = r.node("parameters");
    if (!parameters.IsMap() && !parameters.IsNull()) {
      r.fail("parameters", "must be a mapping of the driver's parameters");
    }
    if (parameters.IsMap()) spec.parameters.document = document;
  }
  if (kind == drivers::DriverKind::kRangeScanner) {
    spec.name = r.string("name");
    if (spec.name.empty()) r.fail("name", "must name the scanner (e.g. front, rear)");
    MapReader m = r.map("mount");
    spec.mount = drivers::read_scanner_mount(m);
  }
  // The line of `type:`/`plugin:`, for the errors of build_system().
  spec.line = r.node(has_type ? "type" : "plugin").Mark().line + 1;
  r.finish();
  return spec;
}

DriverSpec read_driver(MapReader& drivers_section, drivers::DriverKind kind,
                       const std::string& base_dir, const std::string& document) {
  const std::string name = drivers::to_string(kind);
  MapReader r = drivers_section.map(name);
  if (r.has("type") == r.has("plugin")) {
    drivers_section.fail(name, r.has("type")
                                   ? "give either type (a built-in driver) or plugin (a "
                                     "shared object), not both"
                                   : "needs type: <built-in driver> or plugin: <path.so>");
  }
  return read_driver_entry(r, kind, base_dir, document, {"drivers", name});
}

// drivers.range_scanners: a non-empty list, names unique, at most kMaxScanners.
std::vector<DriverSpec> read_range_scanners(MapReader& drivers_section, const std::string& base_dir,
                                            const std::string& document) {
  if (drivers_section.has("range_scanner")) {
    drivers_section.fail("range_scanner",
                         "is now drivers.range_scanners, a list with one entry (name, type or "
                         "plugin, mount, parameters) per scanner");
  }
  std::vector<MapReader> entries = drivers_section.maps("range_scanners");
  if (entries.empty() || entries.size() > static_cast<std::size_t>(kMaxScanners)) {
    drivers_section.fail("range_scanners", "must list 1 to " + std::to_string(kMaxScanners) +
                                               " scanners, got " + std::to_string(entries.size()));
  }
  std::vector<DriverSpec> out;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    DriverSpec spec =
        read_driver_entry(entries[i], drivers::DriverKind::kRangeScanner, base_dir, document,
                          {"drivers", "range_scanners[" + std::to_string(i) + "]"});
    for (const DriverSpec& other : out) {
      if (other.name == spec.name) {
        entries[i].fail("name", "'" + spec.name + "' is already the name of " + other.key_path);
      }
    }
    out.push_back(std::move(spec));
  }
  return out;
}

// The trolley drive's mode must be the crane's (crane.drive.mode): the loop
// sends the controllers' command as a force (CiA 402 CST) or as a speed
// setpoint (CSV), and a drive of the other mode refuses every command (the
// loop would only find out from the drive's command timeout). Checked for
// the built-in drives (sim: mode, default the crane's; canopen_cia402: mode
// cst | csv); a plugin answers for itself.
void check_drive_mode(MapReader& drivers_section, const CraneParams& crane) {
  MapReader d = drivers_section.map("trolley_drive");
  if (!d.has("type") || !d.has("parameters") || !d.node("parameters").IsMap()) return;
  const std::string type = d.node("type").as<std::string>();
  MapReader parameters = d.map("parameters");
  if (!parameters.has("mode") || !parameters.node("mode").IsScalar()) return;
  const std::string mode = parameters.node("mode").as<std::string>();
  const bool speed = crane.velocity_mode();
  std::string wanted;
  if (type == "sim") {
    wanted = speed ? "velocity" : "force";
  } else if (type == "canopen_cia402") {
    if (mode != "cst" && mode != "csv") return;  // the driver names the bad value
    wanted = speed ? "csv" : "cst";
  } else {
    return;
  }
  if (mode != wanted) {
    parameters.fail("mode", "= " + mode + ": the crane's drive is in " +
                                std::string(to_string(crane.drive.mode)) +
                                " mode (crane.drive.mode), so the drive must run in " + wanted);
  }
}

// Ceilings that keep a stream's monitor a safety function: a sample may be
// at most kMaxAgePeriods periods old, and a stream silent for at most
// (kMaxStaleCycles + 1) periods + max_age before it trips (at 20 Hz 0.8 s,
// the longest a state may be carried: below the 1 s the estimator predicts
// over at most; at v_max 0.3 m/s 0.24 m of travel on an old picture).
constexpr double kMaxAgePeriods = 5.0;
constexpr int kMaxStaleCycles = 10;
constexpr int kMaxOverrunFaultCount = 10;

FreshnessLimits read_freshness(MapReader& staleness, const std::string& key,
                               FreshnessLimits fallback, double period_s) {
  if (!staleness.has(key)) return fallback;
  MapReader r = staleness.map(key);
  FreshnessLimits f;
  const double age_s = r.number("max_age_s", Range::open_closed(0.0, 10.0));
  if (age_s > kMaxAgePeriods * period_s + 1e-12) {
    r.fail("max_age_s", "must be at most " + std::to_string(static_cast<int>(kMaxAgePeriods)) +
                            " loop periods (" + std::to_string(kMaxAgePeriods * period_s) +
                            " s): an older sample is no picture of the crane, got " +
                            std::to_string(age_s));
  }
  f.max_age_ns = seconds_to_ns(age_s);
  f.max_stale_cycles = static_cast<int>(r.integer("max_stale_cycles", 1, kMaxStaleCycles));
  r.finish();
  return f;
}

// The learned safe-distance model (safe_distance.file) is learned for ONE
// rope length: its crane fingerprint carries crane.rope_length_m, and
// build_system() refuses a model of another length. A hoist that changes the
// rope beyond that length would leave the braking distance unbounded (a
// longer rope swings slower and stops further), so until the model covers a
// range of lengths the daemon refuses a crane.hoist whose range is more than
// that one length (--check-config too). Without crane.hoist the rope is
// fixed, as it always was. (docs/control.md "Rope length from the hoist".)
// `tolerance_m`: hoist.covered_tolerance_m (0 without the hoist: section).
void check_hoist_covered(MapReader& root, const CraneParams& crane, const std::string& file,
                         double tolerance_m) {
  const HoistParams& h = crane.hoist;
  if (!h.configured) return;
  const double l = crane.rope_length_m;
  if (h.min_length_m >= l - tolerance_m && h.max_length_m <= l + tolerance_m) return;
  char buf[700];
  std::snprintf(buf, sizeof buf,
                "the crane file %s has a hoist (crane.hoist) of range [%.6g, %.6g] m, but the "
                "learned safe-distance model covers only the one rope length crane.rope_length_m "
                "= %.6g m (+- hoist.covered_tolerance_m = %.6g m): the braking distance over the "
                "hoist's range is not bounded, so craned refuses it (narrow the range to "
                "rope_length_m, or remove crane.hoist for a fixed rope)",
                file.c_str(), h.min_length_m, h.max_length_m, l, tolerance_m);
  root.fail("crane_config", buf);
}

// hoist: (optional), after loop: (its staleness falls back to the swing
// sensor's).
void read_hoist(MapReader& root, DaemonConfig& c) {
  if (!root.has("hoist")) {
    check_hoist_covered(root, c.crane, c.crane_file, 0.0);
    return;
  }
  MapReader r = root.map("hoist");
  if (!c.crane.hoist.configured) {
    root.fail("hoist",
              "a rope length input needs the crane's hoist (crane.hoist: min_length_m, "
              "max_length_m, speed_max_mps, accel_max_mps2) in the crane file " +
                  c.crane_file);
  }
  c.hoist.enabled = true;
  // A longer tolerance than a tenth of the rope is no "one rope length".
  c.hoist.covered_tolerance_m =
      r.number("covered_tolerance_m", Range::closed(0.0, 0.1 * c.crane.rope_length_m));
  c.hoist.margin_m = r.number("margin_m", Range::closed(0.0, 0.1));
  c.hoist.staleness =
      read_freshness(r, "staleness", c.loop.staleness.swing_sensor, c.loop.period_s);
  MapReader sensor = r.map("sensor");
  c.drivers.rope_length_sensor = read_driver_entry(sensor, drivers::DriverKind::kRopeLengthSensor,
                                                   c.base_dir, c.text, {"hoist", "sensor"});
  r.finish();
  check_hoist_covered(root, c.crane, c.crane_file, c.hoist.covered_tolerance_m);
}

LoopConfig read_loop(MapReader& r, const CraneParams& crane) {
  LoopConfig c;
  c.period_s = r.number("period_s", Range::closed(0.001, 1.0));
  if (std::abs(c.period_s - crane.period_s) > 1e-12) {
    r.fail("period_s", "= " + std::to_string(c.period_s) +
                           " s must equal crane.period_s = " + std::to_string(crane.period_s) +
                           " s (the controllers are discretised at that period)");
  }
  c.priority = static_cast<int>(r.integer("priority", 0, 99));
  c.cpu = static_cast<int>(r.integer("cpu", -1, 1023));
  c.overrun_fault_count =
      static_cast<int>(r.integer("overrun_fault_count", 1, kMaxOverrunFaultCount));
  c.controller_fault_cycles =
      static_cast<int>(r.integer_or("controller_fault_cycles", c.controller_fault_cycles, 1, 10));
  c.heap_prefault_bytes =
      static_cast<std::size_t>(r.integer_or(
          "heap_prefault_mb", static_cast<std::int64_t>(c.heap_prefault_bytes >> 20), 0, 4096))
      << 20;
  c.stack_prefault_bytes =
      static_cast<std::size_t>(r.integer_or(
          "stack_prefault_kb", static_cast<std::int64_t>(c.stack_prefault_bytes >> 10), 0, 8192))
      << 10;
  if (r.has("staleness")) {
    MapReader s = r.map("staleness");
    c.staleness.swing_sensor =
        read_freshness(s, "swing_sensor", c.staleness.swing_sensor, c.period_s);
    c.staleness.range_scanner =
        read_freshness(s, "range_scanner", c.staleness.range_scanner, c.period_s);
    c.staleness.trolley_drive =
        read_freshness(s, "trolley_drive", c.staleness.trolley_drive, c.period_s);
    s.finish();
  }
  if (r.has("plausibility")) {
    MapReader p = r.map("plausibility");
    PlausibilityConfig& q = c.plausibility;
    q.max_swing_rad = p.number_or("max_swing_rad", q.max_swing_rad, Range::open_closed(0.0, 1.5));
    q.max_swing_step_rad =
        p.number_or("max_swing_step_rad", q.max_swing_step_rad, Range::open_closed(0.0, 1.5));
    q.max_speed_mps = p.number_or("max_speed_mps", q.max_speed_mps, Range::open_closed(0.0, 100.0));
    q.travel_margin_m =
        p.number_or("travel_margin_m", q.travel_margin_m, Range::closed(0.0, 100.0));
    p.finish();
  }
  if (r.has("delay_compensation")) {
    MapReader d = r.map("delay_compensation");
    DelayCompensationConfig& q = c.delay_compensation;
    q.enabled = d.boolean("enabled");
    q.actuation_delay_s = d.number("actuation_delay_s", Range::closed(0.0, 0.1));
    if (q.actuation_delay_s >= c.period_s) {
      d.fail("actuation_delay_s",
             "= " + std::to_string(q.actuation_delay_s) +
                 " s must be below loop.period_s = " + std::to_string(c.period_s) + " s");
    }
    q.max_horizon_s = d.number("max_horizon_s", Range::open_closed(0.0, 0.5));
    d.finish();
  }
  if (c.plausibility.max_speed_mps <= crane.v_max_mps) {
    r.fail("plausibility", "max_speed_mps = " + std::to_string(c.plausibility.max_speed_mps) +
                               " must exceed crane.v_max_mps = " + std::to_string(crane.v_max_mps));
  }
  // Ceilings tied to the crane: a drive twice as fast as it may go, a swing
  // beyond the pendulum model's range, a swing step larger than the swing
  // allowed: none of them is plausible any more.
  if (c.plausibility.max_speed_mps > 2.0 * crane.v_max_mps + 1e-12) {
    r.fail("plausibility",
           "max_speed_mps = " + std::to_string(c.plausibility.max_speed_mps) +
               " must be at most 2 x crane.v_max_mps = " + std::to_string(2.0 * crane.v_max_mps));
  }
  if (c.plausibility.max_swing_rad > 0.5) {
    r.fail("plausibility", "max_swing_rad = " + std::to_string(c.plausibility.max_swing_rad) +
                               " must be at most 0.5 rad (the swing models' range)");
  }
  if (c.plausibility.max_swing_step_rad > c.plausibility.max_swing_rad) {
    r.fail("plausibility",
           "max_swing_step_rad = " + std::to_string(c.plausibility.max_swing_step_rad) +
               " must be at most max_swing_rad = " + std::to_string(c.plausibility.max_swing_rad));
  }
  r.finish();
  return c;
}

MetricsConfig read_metrics(MapReader& r) {
  MetricsConfig c;
  c.enabled = r.boolean("enabled");
  c.listen = r.string_or("listen", MetricsConfig::kDefaultListen);
  if (const std::string why = parse_listen_address(c.listen, c.host, c.port); !why.empty()) {
    r.fail(r.has("listen") ? "listen" : "enabled", why);
  }
  r.finish();
  return c;
}

RecordConfig read_record(MapReader& r, const std::string& base_dir) {
  RecordConfig c;
  c.enabled = r.boolean("enabled");
  if (r.has("folder")) {
    const std::string dir = r.string("folder");
    if (dir.empty()) r.fail("folder", "must not be empty");
    c.folder = safety::resolve_path(base_dir, dir);
  } else if (c.enabled) {
    r.fail("enabled", "record.enabled: true needs record.folder (where the files are written)");
  }
  constexpr std::int64_t kMiB = 1 << 20;
  c.max_file_bytes = static_cast<std::uint64_t>(r.integer_or(
      "max_file_bytes", static_cast<std::int64_t>(c.max_file_bytes), kMiB, std::int64_t{64} << 30));
  c.max_files = static_cast<std::uint32_t>(r.integer_or("max_files", c.max_files, 0, 1'000'000));
  c.max_total_bytes = static_cast<std::uint64_t>(r.integer_or(
      "max_total_bytes", static_cast<std::int64_t>(c.max_total_bytes), 0, std::int64_t{1} << 50));
  if (c.max_total_bytes != 0 && c.max_total_bytes < c.max_file_bytes) {
    r.fail(r.has("max_total_bytes") ? "max_total_bytes" : "max_file_bytes",
           "max_total_bytes = " + std::to_string(c.max_total_bytes) +
               " must be 0 (no limit) or at least max_file_bytes = " +
               std::to_string(c.max_file_bytes) + " (else the open file alone exceeds it)");
  }
  c.zstd = r.choice_or("compression", "zstd", {"none", "zstd"}) == "zstd";
  r.finish();
  return c;
}

}  // namespace

std::string parse_listen_address(const std::string& text, std::string& host, int& port) {
  const std::string quoted = "'" + text + "'";
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos) {
    return quoted + ": must be HOST:PORT, an IPv4 address and a port (e.g. 127.0.0.1:9464)";
  }
  const std::string h = text.substr(0, colon);
  const std::string p = text.substr(colon + 1);
  in_addr addr{};
  if (h.empty() || inet_pton(AF_INET, h.c_str(), &addr) != 1) {
    return quoted + ": the host '" + h +
           "' must be an IPv4 address in dotted form (127.0.0.1 for loopback, 0.0.0.0 for every "
           "interface; no names, no IPv6)";
  }
  if (p.empty() || p.size() > 5 || p.find_first_not_of("0123456789") != std::string::npos) {
    return quoted + ": the port '" + p + "' must be a decimal number in [1, 65535]";
  }
  const int value = std::stoi(p);
  if (value < 1 || value > 65535) {
    return quoted + ": the port " + std::to_string(value) + " is out of range [1, 65535]";
  }
  host = h;
  port = value;
  return {};
}

DaemonConfig read_daemon_config(const std::string& text, const std::string& source) {
  MapReader root = MapReader::from_string(text, source);
  DaemonConfig c;
  c.file = source;
  c.text = text;
  c.base_dir = safety::folder_of(source);

  {
    const CraneFile crane = read_crane_file_reference(root, "crane_config", c.base_dir, root);
    c.crane_file = crane.file;
    c.crane = crane.crane;
    c.controllers = crane.controllers;
  }
  c.safety = safety::read_safety_settings(root, c.base_dir);
  c.safe_distance_file_line = root.map("safe_distance").node("file").Mark().line + 1;

  {
    MapReader r = root.map("controllers");
    c.normal_kind = r.choice("normal", {"fast", "mpc", "ua"});
    c.braking_kind = r.choice("braking", {"optimal", "paper", "ua"});
    r.finish();
  }

  {
    MapReader r = root.map("travel");
    c.travel.x_min_m = r.number("x_min_m", Range::closed(-1e4, 1e4));
    c.travel.x_max_m = r.number("x_max_m", Range::closed(-1e4, 1e4));
    if (c.travel.x_max_m <= c.travel.x_min_m) {
      r.fail("x_max_m", "must be greater than x_min_m = " + std::to_string(c.travel.x_min_m));
    }
    r.finish();
  }

  if (root.has("homing")) {
    MapReader r = root.map("homing");
    const std::string method = r.choice("method", {"none", "offset", "drive"});
    HomingConfig& h = c.homing;
    h.method = method == "none"     ? HomingConfig::Method::kNone
               : method == "offset" ? HomingConfig::Method::kOffset
                                    : HomingConfig::Method::kDrive;
    if (h.method == HomingConfig::Method::kNone && r.has("position_offset_m")) {
      r.fail("position_offset_m",
             "method none takes the drive's position as it is: use method: offset for an offset");
    }
    if (h.method == HomingConfig::Method::kOffset) {
      h.position_offset_m = r.number("position_offset_m", Range::closed(-1e4, 1e4));
    } else if (h.method == HomingConfig::Method::kDrive) {
      h.position_offset_m = r.number_or("position_offset_m", 0.0, Range::closed(-1e4, 1e4));
      h.drive.timeout_s = r.number("timeout_s", Range::open_closed(0.0, 600.0));
      MapReader d = r.map("drive");
      h.drive.method = static_cast<int>(d.integer("method", -128, 127));
      if (h.drive.method == 0) d.fail("method", "= 0 is 'no homing' in CiA 402 (0x6098)");
      h.drive.switch_speed_mps = d.number("switch_speed_mps", Range::open_closed(0.0, 1.0));
      h.drive.zero_speed_mps =
          d.number_or("zero_speed_mps", h.drive.switch_speed_mps, Range::open_closed(0.0, 1.0));
      h.drive.acceleration_mps2 = d.number("acceleration_mps2", Range::open_closed(0.0, 10.0));
      h.drive.home_offset_m = d.number_or("home_offset_m", 0.0, Range::closed(-1e4, 1e4));
      d.finish();
    }
    if (h.method != HomingConfig::Method::kDrive && r.has("timeout_s")) {
      r.fail("timeout_s", "only method drive runs a homing procedure (method is " + method + ")");
    }
    if (h.method != HomingConfig::Method::kDrive && r.has("drive")) {
      r.fail("drive", "only method drive runs a homing procedure (method is " + method + ")");
    }
    r.finish();
  }

  if (root.has("startup")) {
    MapReader r = root.map("startup");
    c.startup_armed = r.boolean_or("armed", false);
    if (r.has("goto_m")) {
      const double target = r.number("goto_m", Range::closed(c.travel.x_min_m, c.travel.x_max_m));
      if (!c.startup_armed) {
        r.fail("goto_m",
               "needs startup.armed: true (craned starts latched in FAULT and refuses "
               "every motion until an operator's RESET), got goto_m = " +
                   std::to_string(target) + " without it");
      }
      c.startup_goto_m = target;
    }
    r.finish();
  }

  {
    MapReader r = root.map("drivers");
    c.drivers.swing_sensor = read_driver(r, drivers::DriverKind::kSwingSensor, c.base_dir, text);
    c.drivers.range_scanners = read_range_scanners(r, c.base_dir, text);
    c.drivers.trolley_drive = read_driver(r, drivers::DriverKind::kTrolleyDrive, c.base_dir, text);
    check_drive_mode(r, c.crane);
    r.finish();
  }

  if (root.has("world")) {
    MapReader r = root.map("world");
    c.world = drivers::sim::read_sim_world_config(r, c.crane.hoist);
  } else if (c.drivers.any_sim()) {
    root.fail("world", "required key is missing: a driver of type 'sim' needs the simulated world");
  }

  {
    MapReader r = root.map("perception");
    c.perception = perception::read_obstacle_detector_config(r);
    // Each scanner's detector takes that scanner's mount (build_system()).
    c.look_ahead_line = r.node("look_ahead_m").Mark().line + 1;
  }

  if (root.has("estimator")) {
    MapReader r = root.map("estimator");
    c.estimator.angle_noise_rad =
        r.number_or("angle_noise_rad", c.estimator.angle_noise_rad, Range::open_closed(0.0, 0.1));
    c.estimator.swing_accel_noise_radps2 =
        r.number_or("swing_accel_noise_radps2", c.estimator.swing_accel_noise_radps2,
                    Range::open_closed(0.0, 100.0));
    r.finish();
  }

  {
    MapReader r = root.map("loop");
    c.loop = read_loop(r, c.crane);
  }
  read_hoist(root, c);

  {
    MapReader r = root.map("dds");
    c.dds = dds::read_dds_settings(r);
  }

  if (root.has("stop_monitor")) {
    MapReader r = root.map("stop_monitor");
    const std::string dir = r.string("state_directory");
    if (dir.empty()) r.fail("state_directory", "must not be empty");
    c.stop_state_directory = safety::resolve_path(c.base_dir, dir);
    r.finish();
  }

  if (root.has("metrics")) {
    MapReader r = root.map("metrics");
    c.metrics = read_metrics(r);
  }

  if (root.has("record")) {
    MapReader r = root.map("record");
    c.record = read_record(r, c.base_dir);
  }

  root.finish();
  return c;
}

const char* to_string(HomingConfig::Method m) {
  switch (m) {
    case HomingConfig::Method::kNone:
      return "none";
    case HomingConfig::Method::kOffset:
      return "offset";
    case HomingConfig::Method::kDrive:
      return "drive";
  }
  return "none";
}

DaemonConfig load_daemon_config(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw config::ConfigError("", 0, file + ": cannot open the file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return read_daemon_config(buffer.str(), file);
}

}  // namespace craned::daemon
