// The daemon's configuration (config/craned.yaml), read strictly at start-up:
// every key is checked for type and range, unknown keys are errors at every
// level, and each error names file:line, the key path and the value
// (config::ConfigError). `craned --check-config` runs exactly this reader and
// build_system() (daemon_system.hpp), and starts nothing.
//
// Sections (docs/daemon.md lists every key):
//
//   crane_config:          the crane-and-controllers file (config/crane.yaml:
//                          crane: and the controller sections braking_mpc,
//                          paper_braking_mpc, positioning_mpc, fast_positioning,
//                          uniform_acceleration), by path relative to this file
//                          (craned/controllers/crane_file.hpp); defining one of
//                          its sections here as well is an error
//   safe_distance, supervisor:
//                          craned::safety::read_safety_settings (the learned
//                          model file is safe_distance.file)
//   controllers:           normal: fast | mpc | ua;  braking: optimal | paper | ua
//   startup:               optional armed (default false: craned starts latched
//                          in FAULT, no motion until an operator's RESET; true:
//                          IDLE, for the simulated demo only) and goto_m (a
//                          GOTO in the first cycle with a scan; needs armed: true)
//   drivers:               swing_sensor, range_scanners (a list), trolley_drive; each
//                          either `type: <built-in>` or `plugin: <path.so>`,
//                          plus an optional `parameters:` mapping for configure();
//                          each range scanner also its required `name:`
//                          (unique) and `mount:` (its pose on the trolley,
//                          craned/drivers/scanner_mount.hpp)
//   world:                 the simulated hall (required when a driver is "sim")
//   hoist:                 the rope length input (optional; HoistConfig)
//   perception:            the obstacle detector (corridor, clusters; its scanner
//                          poses are drivers.range_scanners[i].mount)
//   estimator:             the swing-rate observer's noise model
//   loop:                  period, priority, CPU, overrun and staleness limits,
//                          delay compensation (craned/daemon/delay_compensator.hpp)
//   travel:                x_min_m, x_max_m (GOTO targets, plausibility), in the
//                          homed frame: x = the drive's position + homing.position_offset_m
//   homing:                optional (absent: method none): method none | offset |
//                          drive, position_offset_m, timeout_s and, for drive,
//                          drive: {method, switch_speed_mps, zero_speed_mps,
//                          acceleration_mps2, home_offset_m} (docs/drivers.md, "Homing")
//   dds:                   craned::dds::read_dds_settings
//   stop_monitor:          optional: state_directory (the stop-performance
//                          monitor's history; stop_monitor_service.hpp)
//   metrics:               optional: enabled, listen ("127.0.0.1:9464"): the
//                          Prometheus endpoint (craned/metrics/metrics_service.hpp);
//                          absent: off
//   record:                optional: enabled, folder, max_file_bytes, max_files,
//                          max_total_bytes, compression (none | zstd): the MCAP
//                          recording of every driver sample, drive command, DDS
//                          command, event and cycle (docs/replay.md); absent: off
//
// Threads: start-up only.
#pragma once

#include <yaml-cpp/yaml.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/daemon/delay_compensator.hpp"
#include "craned/daemon/sample_monitor.hpp"
#include "craned/daemon/swing_observer.hpp"
#include "craned/dds/settings.hpp"
#include "craned/drivers/registry.hpp"
#include "craned/drivers/scanner_mount.hpp"
#include "craned/drivers/sim/world.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/perception/obstacle_detector.hpp"
#include "craned/safety/safety_config.hpp"

namespace craned::daemon {

/// Where one driver comes from, and its parameters (validated by the
/// driver's own configure() in build_system()).
struct DriverSpec {
  drivers::DriverKind kind = drivers::DriverKind::kSwingSensor;
  std::string type;         ///< built-in type name; empty for a plugin
  std::string plugin_path;  ///< resolved path of the shared object; empty for a built-in
  /// The `parameters:` mapping, as the driver receives it in configure()
  /// (the configuration's text and the keys to the mapping; no text when absent).
  drivers::DriverParameters parameters;
  std::string source;    ///< the configuration file, for messages
  std::string key_path;  ///< "drivers.swing_sensor", "drivers.range_scanners[1]"
  int line = 0;          ///< line of `type:` / `plugin:`
  /// A range scanner's mounting pose on the trolley (its required `mount:`;
  /// absent for the other kinds, where `mount:` is an unknown key). The one
  /// place the pose is configured: perception and the sim lidar use it.
  std::optional<drivers::ScannerMount> mount;
  std::string name;  ///< a range scanner's `name:` ("front"); else the kind
  bool is_sim() const { return plugin_path.empty() && type == "sim"; }
  /// Type replay: the samples of a recording (drivers/replay), on the sim clock.
  bool is_replay() const { return plugin_path.empty() && type == "replay"; }
};

/// The most range scanners a crane may list (the loop's buffers are sized for it).
inline constexpr int kMaxScanners = 4;

struct DriversConfig {
  DriverSpec swing_sensor;
  /// One or more (drivers.range_scanners, a list): each with its own mount;
  /// the perception fuses them and checks that they cover each direction.
  std::vector<DriverSpec> range_scanners;
  DriverSpec trolley_drive;
  /// The hoist's rope length input (craned.yaml hoist.sensor); absent: the
  /// rope has the fixed length crane.rope_length_m.
  std::optional<DriverSpec> rope_length_sensor;
  bool any_sim() const {
    for (const DriverSpec& d : range_scanners) {
      if (d.is_sim()) return true;
    }
    if (rope_length_sensor && rope_length_sensor->is_sim()) return true;
    return swing_sensor.is_sim() || trolley_drive.is_sim();
  }
  /// Every driver is simulated or replayed (the only drivers for --clock sim).
  bool all_simulated() const {
    for (const DriverSpec& d : range_scanners) {
      if (!d.is_sim() && !d.is_replay()) return false;
    }
    if (rope_length_sensor && !rope_length_sensor->is_sim()) return false;
    return (swing_sensor.is_sim() || swing_sensor.is_replay()) &&
           (trolley_drive.is_sim() || trolley_drive.is_replay());
  }
  bool any_replay() const {
    for (const DriverSpec& d : range_scanners) {
      if (d.is_replay()) return true;
    }
    return swing_sensor.is_replay() || trolley_drive.is_replay();
  }
  bool all_sim() const {
    for (const DriverSpec& d : range_scanners) {
      if (!d.is_sim()) return false;
    }
    return swing_sensor.is_sim() && trolley_drive.is_sim();
  }
};

/// craned.yaml `hoist:` (optional; needs crane.hoist): the rope length input
/// and how it is judged each cycle (RopeLengthMonitor, rope_length_monitor.hpp).
///
///   hoist:
///     sensor: {type: sim, parameters: {...}}  # a rope_length_sensor driver
///     covered_tolerance_m: 0.02   # |l - crane.rope_length_m| beyond this: outside
///                                 # the learned model (a fault that brakes)
///     margin_m: 0.01              # measurement tolerance of the plausibility checks
///     staleness: {max_age_s: 0.06, max_stale_cycles: 3}   # optional (the swing sensor's)
struct HoistConfig {
  bool enabled = false;              ///< the section is present
  double covered_tolerance_m = 0.0;  ///< the learned model covers rope_length_m +- this
  double margin_m = 0.0;             ///< plausibility: range and rate widened by this
  FreshnessLimits staleness;
};

struct StalenessConfig {
  FreshnessLimits swing_sensor{60'000'000, 3};
  FreshnessLimits range_scanner{150'000'000, 4};
  FreshnessLimits trolley_drive{60'000'000, 3};
};

/// Values no healthy crane produces; one of them is a fault at once.
struct PlausibilityConfig {
  double max_swing_rad = 0.35;       ///< |theta| above this: encoder fault
  double max_swing_step_rad = 0.05;  ///< change between consecutive fresh samples
  double max_speed_mps = 0.6;        ///< |v| above this: drive feedback fault
  double travel_margin_m = 0.2;      ///< x outside the travel limits by more than this
};

struct LoopConfig {
  double period_s = 0.05;       ///< must equal crane.period_s
  int priority = 80;            ///< SCHED_FIFO 1..99; 0 = normal scheduling on purpose
  int cpu = -1;                 ///< CPU of the control thread; -1 = any
  int overrun_fault_count = 3;  ///< this many overruns in a row: FAULT
  int controller_fault_cycles =
      3;  ///< the active controller failing this many cycles in a row: FAULT
  std::size_t heap_prefault_bytes = 16u << 20;
  std::size_t stack_prefault_bytes = 256u << 10;
  StalenessConfig staleness;
  PlausibilityConfig plausibility;
  DelayCompensationConfig delay_compensation;
};

struct TravelLimits {
  double x_min_m = 0.0;
  double x_max_m = 3.0;
};

/// homing: how the trolley's position becomes absolute (docs/drivers.md, "Homing").
///   none:   the drive's position is absolute as it is (the default; today's behaviour)
///   offset: absolute (an absolute encoder), shifted: x = position + position_offset_m
///   drive:  relative until the drive's homing procedure (HOME command) has run;
///           until then GOTO is refused; x = position + position_offset_m after it
struct HomingConfig {
  enum class Method : std::uint8_t { kNone, kOffset, kDrive };
  Method method = Method::kNone;
  double position_offset_m = 0.0;
  drivers::HomingParameters drive;  ///< method drive: handed to the drive's configure_homing()
  bool required() const { return method == Method::kDrive; }
};
const char* to_string(HomingConfig::Method m);

/// metrics: the Prometheus endpoint. Its listen address is an IPv4 address
/// and a port, "127.0.0.1:9464" (loopback by default: the endpoint has no
/// authentication).
struct MetricsConfig {
  static constexpr const char* kDefaultListen = "127.0.0.1:9464";
  bool enabled = false;
  std::string listen = kDefaultListen;  ///< "HOST:PORT" as configured
  std::string host = "127.0.0.1";       ///< its IPv4 address
  int port = 9464;                      ///< 1..65535
  bool loopback() const { return host.rfind("127.", 0) == 0; }
};

/// Splits "HOST:PORT" (HOST an IPv4 address in dotted form, PORT 1..65535,
/// decimal). Empty on success (host and port set), else why not, naming
/// the value ("'localhost:9464': the host must be an IPv4 address ...").
std::string parse_listen_address(const std::string& text, std::string& host, int& port);

/// record: the MCAP recording of the service (craned --record FILE writes
/// one file instead; docs/replay.md). Sizes in bytes; 0: no limit.
struct RecordConfig {
  bool enabled = false;
  std::string folder;                          ///< resolved; must exist at start
  std::uint64_t max_file_bytes = 64ull << 20;  ///< rotate at this size (>= 1 MiB)
  std::uint32_t max_files = 100;               ///< the newest kept (0: no limit)
  std::uint64_t max_total_bytes = 4ull << 30;  ///< bytes kept (0: no limit; else >= max_file_bytes)
  bool zstd = true;                            ///< compression: zstd (true) | none
};

struct DaemonConfig {
  std::string file;        ///< the configuration file
  std::string base_dir;    ///< its folder: relative paths are resolved against it
  std::string crane_file;  ///< the crane-and-controllers file named by crane_config (resolved)
  CraneParams crane;
  std::shared_ptr<const ControllersConfig> controllers;
  std::string normal_kind;   ///< "fast" | "mpc" | "ua"
  std::string braking_kind;  ///< "optimal" | "paper" | "ua"
  safety::SafetySettings safety;
  int safe_distance_file_line = 0;  ///< line of safe_distance.file, for the model's errors
  /// startup.armed: true: start in IDLE (the simulated demo); otherwise (the
  /// default, and every crane) start latched in FAULT until an operator's RESET.
  bool startup_armed = false;
  std::optional<double> startup_goto_m;  ///< only with startup_armed
  DriversConfig drivers;
  /// stop_monitor.state_directory (resolved): where the stop-performance
  /// monitor keeps its history (stop-history.json; systemd's
  /// StateDirectory=craned gives /var/lib/craned). Empty (no stop_monitor
  /// section): the history is kept in memory only, never persisted (the
  /// simulated demo; craned warns on hardware drivers).
  std::string stop_state_directory;
  std::optional<drivers::sim::SimWorldConfig> world;  ///< present iff `world:` is
  perception::ObstacleDetectorConfig perception;
  int look_ahead_line =
      0;  ///< line of perception.look_ahead_m (checked against the model in build_system)
  SwingObserverConfig estimator;
  LoopConfig loop;
  HoistConfig hoist;  ///< hoist: (absent: fixed rope, no rope length input)
  TravelLimits travel;
  HomingConfig homing;
  dds::DdsSettings dds;
  MetricsConfig metrics;  ///< metrics: (absent: off)
  RecordConfig record;    ///< record: (absent: off)
  std::string text;       ///< the configuration's text as read (the recording attaches it)
};

/// Reads and validates `file`. Throws config::ConfigError.
DaemonConfig load_daemon_config(const std::string& file);
/// Same, from text; `source` is the file name used in messages, and relative
/// paths are resolved against its folder.
DaemonConfig read_daemon_config(const std::string& text, const std::string& source);

}  // namespace craned::daemon
