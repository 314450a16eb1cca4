// craned: the crane's real-time servo daemon.
//
//   craned --check-config FILE | --version
//   craned --config FILE [--check-config] [--clock real|sim] [--duration S]
//          [--log run.csv] [--summary run.json] [--status] [--no-dds]
//          [--stop-timeout S] [--record FILE.mcap]
//
// Exit status: 0 after a controlled stop (or a valid --check-config); 2 for
// a configuration or command-line error, including a --duration out of
// range and a --log / --summary file that cannot be created (nothing was
// started, nothing moved); 1 for any other start-up failure; 3 when another craned already runs
// with the same dds.crane_id on the DDS domain (nothing was started); 4 after a controlled stop
// when the CSV log or the summary could not be written in full (a write, flush or close failed:
// disk full, /dev/full, I/O error; the message names the file). A write error does not stop the
// crane: the log is a record, not a safety function. 5 after a --clock sim run that ended latched
// in FAULT or ESTOP (the summary's final_mode; a write error's 4 takes precedence). A start is
// latched in FAULT until an operator's RESET unless the configuration has startup.armed: true (the
// simulated demo, config/craned.yaml).
//
// Start-up order: configuration, output files, DDS and telemetry threads,
// then the drivers' activation (the drive is enabled at its end), then the
// first cycle one period after the activation completed (never earlier: a
// cycle released before a slow activation would start late by all of it).
// The drive watches the control thread from its activation on
// (drivers/include/craned/drivers/stall_timeout.hpp), so nothing slow may
// come between the activation and the first cycle.
//
// --stop-timeout S (default 6 s): SIGTERM -> at rest at most this long,
// else the drive's own quick stop (never just disabled while it moves), and
// the drive disabled at rest or ControlLoop::kQuickStopAllowanceS (1.5 s)
// later. It must stay below the unit's TimeoutStopSec with a margin for that
// quick stop, deactivating the drivers and writing the files
// (systemd/craned.service; tests/daemon/service/verify_unit.sh checks it).
//
// Threads (docs/daemon.md has the table): this main thread sets everything
// up, then waits for SIGTERM/SIGINT (blocked everywhere, taken with
// sigtimedwait), feeds the systemd watchdog while the loop's cycle counter
// advances and prints the status lines. The control thread runs
// ControlLoop::run; the telemetry thread writes the CSV and the summary; the
// event thread (dds::EventHub) gives every event to the journal and, with DDS,
// to the DDS bridge, which has its publisher and command threads. With
// metrics.enabled the metrics thread feeds the Prometheus endpoint from the
// loop's MetricsQueue (its HTTP server has threads of its own).
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "craned/daemon/clock.hpp"
#include "craned/daemon/control_loop.hpp"
#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/daemon/rt_setup.hpp"
#include "craned/daemon/run_summary.hpp"
#include "craned/daemon/stop_monitor_service.hpp"
#include "craned/daemon/telemetry_sink.hpp"
#include "craned/dds/bridge.hpp"
#include "craned/dds/event_hub.hpp"
#include "craned/dds/journal.hpp"
#include "craned/dds/participant.hpp"
#include "craned/dds/settings.hpp"
#include "craned/metrics/metrics_service.hpp"
#include "craned/recording/daemon_recorder.hpp"
#include "craned/service/logging.hpp"
#include "craned/service/notify.hpp"
#include "craned/service/watchdog_gate.hpp"
#include "craned/tools/cli.hpp"
#include "craned/version/version.hpp"

namespace {

using namespace craned;
using namespace craned::daemon;

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitConfig = 2;
constexpr int kExitCraneIdConflict = 3;
constexpr int kExitOutput = 4;
constexpr int kExitLatched = 5;

// --duration: at least one period (fewer cycles than one run forever: 0
// cycles means "no limit" to the loop), at most a week (longer runs are
// service runs: no --duration, stopped by SIGTERM).
constexpr double kMaxDurationS = 7.0 * 24.0 * 3600.0;
constexpr double kDefaultStopTimeoutS = 6.0;
constexpr double kMaxStopTimeoutS = 60.0;

struct Options {
  std::string config;
  bool check_only = false;
  std::string clock = "real";
  std::optional<double> duration_s;  ///< none: run until SIGTERM
  std::string csv;
  std::string summary;
  bool status = false;
  bool dds = true;
  double stop_timeout_s = kDefaultStopTimeoutS;
  std::string record;  ///< --record FILE.mcap: one recording (else the record: section's)
};

/// Empty when `d` is a usable --duration for a loop of `period_s`.
std::string check_duration(double d, double period_s) {
  char buf[256];
  if (!std::isfinite(d)) {
    std::snprintf(buf, sizeof buf, "--duration %g: must be a finite number of seconds", d);
  } else if (d < period_s) {
    std::snprintf(buf, sizeof buf,
                  "--duration %g: must be at least one loop period (%g s); leave it out to run "
                  "until SIGTERM",
                  d, period_s);
  } else if (d > kMaxDurationS) {
    std::snprintf(buf, sizeof buf,
                  "--duration %g: must be at most %g s (7 days); leave it out to run until SIGTERM",
                  d, kMaxDurationS);
  } else {
    return {};
  }
  return buf;
}

/// The summary file, opened at start-up (a bad path fails before anything
/// moves) and written at exit with every error checked.
class SummaryFile {
 public:
  /// Empty path: no summary. Throws std::runtime_error naming the file.
  explicit SummaryFile(std::string path) : path_(std::move(path)) {
    if (path_.empty()) return;
    file_ = std::fopen(path_.c_str(), "w");
    if (file_ == nullptr) {
      throw std::runtime_error(path_ + ": cannot create the summary: " + std::strerror(errno));
    }
  }
  ~SummaryFile() {
    if (file_ != nullptr) std::fclose(file_);
  }
  SummaryFile(const SummaryFile&) = delete;
  SummaryFile& operator=(const SummaryFile&) = delete;
  /// Writes `text` and closes; empty on success, else what failed.
  std::string write(const std::string& text) {
    if (file_ == nullptr) return {};
    errno = 0;
    const bool wrote = std::fputs(text.c_str(), file_) >= 0 && std::fputc('\n', file_) != EOF;
    const bool flushed = std::fflush(file_) == 0;
    const int err = errno;
    const bool bad = std::ferror(file_) != 0;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    if (wrote && flushed && !bad && closed) return {};
    return path_ + ": cannot write the summary: " +
           (err != 0 ? std::strerror(err) : "write, flush or close failed");
  }

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
};

void deactivate_all(DaemonSystem& s, TimeNs now) {
  s.trolley_drive->deactivate(now);  // the drive first: it ends disabled
  for (auto& scanner : s.range_scanners) scanner->deactivate(now);
  s.swing_sensor->deactivate(now);
  if (s.rope_length_sensor) s.rope_length_sensor->deactivate(now);
}

// Each driver gets the time of its own activation (a slow one must not make
// the next look as if it had been active for that long).
bool activate_all(DaemonSystem& s, LoopClock& clock) {
  struct Step {
    const char* name;
    drivers::Driver* driver;
  };
  std::vector<Step> steps = {{"swing_sensor", s.swing_sensor.get()}};
  for (auto& scanner : s.range_scanners) steps.push_back({"range_scanners", scanner.get()});
  if (s.rope_length_sensor) steps.push_back({"rope_length_sensor", s.rope_length_sensor.get()});
  steps.push_back({"trolley_drive", s.trolley_drive.get()});
  for (const Step& step : steps) {
    const drivers::Result r = step.driver->activate(clock.now());
    if (!r.ok) {
      spdlog::error("drivers.{}: activation failed: {}", step.name, r.message);
      deactivate_all(s, clock.now());
      return false;
    }
    spdlog::info("drivers.{}: active", step.name);
  }
  return true;
}

int run(const Options& opt) {
  // 1. Configuration: everything is read and checked before anything starts.
  DaemonConfig config;
  DaemonSystem system;
  try {
    config = load_daemon_config(opt.config);
    system = build_system(config);
    if (opt.clock == "sim" && !config.drivers.all_simulated()) {
      std::fprintf(stderr, "craned: --clock sim needs every driver of type sim or replay (%s)\n",
                   opt.config.c_str());
      return kExitConfig;
    }
    if (opt.clock != "sim" && config.drivers.any_replay()) {
      std::fprintf(stderr,
                   "craned: drivers of type replay deliver a recording on the simulated clock: "
                   "run with --clock sim (%s)\n",
                   opt.config.c_str());
      return kExitConfig;
    }
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "craned: configuration error: %s\n", e.what());
    return kExitConfig;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "craned: configuration error: %s: %s\n", opt.config.c_str(), e.what());
    return kExitConfig;
  }
  if (opt.duration_s) {
    if (const std::string why = check_duration(*opt.duration_s, config.loop.period_s);
        !why.empty()) {
      std::fprintf(stderr, "craned: %s\n", why.c_str());
      return kExitConfig;
    }
  }
  if (!std::isfinite(opt.stop_timeout_s) || !(opt.stop_timeout_s >= config.loop.period_s) ||
      opt.stop_timeout_s > kMaxStopTimeoutS) {
    std::fprintf(stderr,
                 "craned: --stop-timeout %g: must be between one loop period (%g s) and %g s\n",
                 opt.stop_timeout_s, config.loop.period_s, kMaxStopTimeoutS);
    return kExitConfig;
  }
  if (config.startup_armed && !config.drivers.any_sim()) {
    spdlog::warn(
        "{}: startup.armed: true on hardware drivers: craned starts (and restarts) without an "
        "operator's RESET; for a test bench only, never on a crane in service",
        opt.config);
  }
  if (opt.check_only) {
    std::printf("%s: configuration OK\n", opt.config.c_str());
    return kExitOk;
  }
  const bool sim_clock = opt.clock == "sim";
  if (sim_clock && !opt.duration_s) {
    std::fprintf(stderr, "craned: --clock sim needs --duration S\n");
    return kExitConfig;
  }

  // The output files, before anything starts: a path that cannot be created
  // fails now, not at exit.
  // (The queue before the sink: the sink drains it when it is destroyed.)
  auto telemetry = std::make_unique<TelemetryQueue>();
  std::unique_ptr<SummaryFile> summary_file;
  std::unique_ptr<TelemetrySink> sink;
  try {
    summary_file = std::make_unique<SummaryFile>(opt.summary);
    const perception::ObstacleDetector::Corridor corridor =
        system.detectors.front()->corridor(0.0, 1);
    SummaryAccumulator summary(config.crane, config.safety, system.world ? &*config.world : nullptr,
                               corridor.half_width_m);
    sink = std::make_unique<TelemetrySink>(*telemetry, std::move(summary), opt.csv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "craned: %s\n", e.what());
    return kExitConfig;
  }
  // The recording (--record FILE, or the record: section): its first file
  // is created now (a path that cannot be made fails before anything
  // moves); the drivers are wrapped so that what they deliver and are told
  // is recorded at the driver interface.
  std::unique_ptr<recording::DaemonRecorder> recorder;
  if (!opt.record.empty() || config.record.enabled) {
    try {
      recording::RecordingSetup setup;
      setup.file = opt.record;
      setup.clock = opt.clock;
      setup.backpressure = sim_clock;  // a simulated run is recorded complete
      recorder = std::make_unique<recording::DaemonRecorder>(config, setup);
      recorder->wrap(system);
      recorder->start();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "craned: recording: %s\n", e.what());
      return kExitConfig;
    }
    spdlog::info("recording to {}", recorder->stats().current_file);
  }

  // 2. Signals: blocked in every thread (they inherit the mask), taken here.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  // 3. Real-time memory: locked and prefaulted before the threads start.
  if (!sim_clock) {
    const MemoryLockResult mem = lock_memory(config.loop.heap_prefault_bytes);
    if (!mem.warning.empty()) spdlog::warn("memory: {}", mem.warning);
  }

  auto channels = std::make_unique<dds::RtChannels>();
  // Every event of the daemon goes through one thread: the journal always,
  // DDS when it runs (dds::EventHub).
  // The bridge is destroyed before the hub it posts into; once the hub has
  // started, every way out stops it first (it delivers to the bridge).
  dds::JournalSink journal;
  dds::EventHub events(channels->events);
  events.add_sink(journal);
  std::unique_ptr<dds::DdsBridge> bridge;
  if (opt.dds) {
    try {
      bridge = std::make_unique<dds::DdsBridge>(
          dds::make_bridge_config(config.dds, config.travel.x_min_m, config.travel.x_max_m),
          *channels, events);
      if (bridge->secure()) {
        spdlog::info("dds: DDS Security on: identity {} ({})",
                     dds::certificate_common_name(config.dds.security->certificate),
                     config.dds.security->certificate);
      } else {
        spdlog::warn(
            "dds: DDS Security is OFF (no dds.security in {}): anyone on DDS domain {} can "
            "command this crane and forge its state; use it on a closed loopback or lab network "
            "only (docs/security.md)",
            opt.config, config.dds.domain_id);
      }
      bridge->check_unique();
    } catch (const dds::CraneIdConflict& e) {
      spdlog::error("dds: {}; not starting (exit {})", e.what(), kExitCraneIdConflict);
      return kExitCraneIdConflict;
    } catch (const std::exception& e) {
      spdlog::error("dds: {}", e.what());
      return kExitFailure;
    }
    events.add_sink(*bridge);
  }

  // 4. The other threads first (the DDS bridge, telemetry): nothing slow
  // may come between the drive's activation and the first cycle.
  ControlLoop loop(config, system, *channels, *telemetry);
  if (recorder) loop.set_tap(recorder.get());
  // The stop-performance monitor (state model only): its history read now
  // (a corrupt file is a start-up error naming it), this model's persisted
  // region margins onto the predictor before the first cycle.
  std::unique_ptr<StopMonitorService> stop_monitor;
  if (safety::StatePredictor* predictor = system.safety->state_predictor();
      predictor != nullptr && system.safety->uses_state_model()) {
    try {
      stop_monitor = std::make_unique<StopMonitorService>(
          stop_history_file(config.stop_state_directory), system.safety->model().content_sha256,
          predictor->region_count(), loop.stop_channels(), events);
    } catch (const std::exception& e) {
      spdlog::error("stop monitor: {}; not starting", e.what());
      return kExitFailure;
    }
    const int widened = stop_monitor->apply_startup_margins(*predictor);
    if (stop_monitor->monitor().leftover_removed()) {
      spdlog::warn(
          "stop monitor: removed {}.tmp, left by a write that a crash or power loss "
          "interrupted (never read: the history is the file it was to replace)",
          stop_monitor->history_file());
    }
    if (config.stop_state_directory.empty()) {
      const std::string what =
          "stop monitor: no stop_monitor.state_directory: the stop history and its widened "
          "margins are kept in memory only and lost at exit";
      if (config.drivers.all_sim()) {
        spdlog::info("{}", what);
      } else {
        spdlog::warn("{} (set it to systemd's StateDirectory, /var/lib/craned)", what);
      }
    } else if (stop_monitor->monitor().margins_from_other_model()) {
      spdlog::warn(
          "stop monitor: {} was written for another model: its history is kept, its region "
          "margins are not applied (this model starts from its learned margins)",
          stop_monitor->history_file());
    } else {
      spdlog::info("stop monitor: {}: {} stops, {} region margin(s) widened applied",
                   stop_monitor->history_file(), stop_monitor->monitor().history().size(), widened);
    }
  }
  // The Prometheus endpoint (metrics:): bound now, so that a port in use
  // fails the start before anything moves. It reads what the loop pushes
  // into its own queue (never waited for), the events and the DDS counters.
  std::unique_ptr<MetricsQueue> metrics_queue;
  std::unique_ptr<metrics::MetricsService> metrics_service;
  if (config.metrics.enabled) {
    metrics_queue = std::make_unique<MetricsQueue>();
    try {
      metrics_service =
          std::make_unique<metrics::MetricsService>(*metrics_queue, config.loop.period_s);
      metrics_service->serve(config.metrics);
    } catch (const std::exception& e) {
      spdlog::error("{}; not starting (exit {})", e.what(), kExitFailure);
      return kExitFailure;
    }
    metrics_service->add_poller([&bridge, &events](metrics::MetricsSink& m) {
      if (bridge) m.update_dds(bridge->stats());
      m.update_event_posts_dropped(events.dropped());
    });
    events.add_sink(metrics_service->sink());
    loop.set_metrics_queue(metrics_queue.get());
    if (config.metrics.loopback()) {
      spdlog::info("metrics: Prometheus endpoint on http://{}/metrics", metrics_service->address());
    } else {
      spdlog::warn(
          "metrics: Prometheus endpoint on http://{}/metrics, NOT on loopback: anyone who "
          "reaches this address reads the crane's state (no authentication)",
          metrics_service->address());
    }
  }
  if (sim_clock) loop.set_backpressure(true);  // never drop telemetry in simulated time
  loop.set_shutdown_timeout(opt.stop_timeout_s);
  // The event and DDS threads start before the drivers, so that nothing but
  // the loop's own set-up lies between a driver's activation and the first
  // cycle (its staleness budget). A command that arrives now waits in its
  // queue for the first cycle.
  events.start();
  sink->start();
  if (bridge) bridge->start();
  if (stop_monitor) stop_monitor->start();
  if (metrics_service) metrics_service->start();
  const auto stop_threads = [&] {
    if (stop_monitor) stop_monitor->stop();  // its last events before the hub stops
    events.stop();
    if (metrics_service) metrics_service->stop();  // it polls the bridge: before it goes
    if (bridge) bridge->stop();
    bridge.reset();  // before the hub it posts into
  };

  // 5. Drivers up: the drive is enabled at the end of its activate().
  MonotonicClock real_clock;
  SimulatedClock sim_clock_source(0);
  LoopClock& clock = sim_clock ? static_cast<LoopClock&>(sim_clock_source) : real_clock;
  const TimeNs start_ns = clock.now();
  if (system.world) system.world->start(start_ns);
  if (!activate_all(system, clock)) {
    stop_threads();
    sink->stop();
    return kExitFailure;
  }
  // The first cycle one period after the activation completed (in simulated
  // time the activation takes no time: at once).
  const TimeNs activated_ns = clock.now();
  const TimeNs period_ns = drivers::from_seconds(config.loop.period_s);
  const TimeNs first_release = sim_clock ? activated_ns : activated_ns + period_ns;
  loop.start(first_release);
  const auto max_cycles =
      opt.duration_s
          ? static_cast<std::uint64_t>(std::llround(*opt.duration_s / config.loop.period_s))
          : 0;

  {
    // The supervisor's mode before the first cycle (IDLE), not a default.
    const dds::StateRecord none;
    const dds::Mode initial = to_dds_mode(loop.mode());
    std::string what = version::version_line("craned") + " started";
    if (bridge) {
      what += ": crane " + config.dds.crane_id + " on DDS domain " +
              std::to_string(config.dds.domain_id) +
              (bridge->secure() ? ", DDS Security on" : ", DDS Security OFF");
    } else {
      what += " without DDS";
    }
    what += config.startup_armed ? "; armed at start (startup.armed)"
                                 : "; latched in FAULT until an operator's RESET";
    events.post(dds::make_event(dds::EventKind::kStarted, dds::monotonic_ns(), initial, initial,
                                none, 0.0, what));
  }

  std::atomic<bool> loop_done{false};
  RtThreadOptions rt;
  rt.priority = sim_clock ? 0 : config.loop.priority;  // simulated time: no need to starve others
  rt.cpu = sim_clock ? -1 : config.loop.cpu;
  RtThread control;
  const RtThreadResult started = control.start(rt, [&] {
    loop.run(clock, first_release, max_cycles);
    loop_done = true;
  });
  if (!started.started) {
    spdlog::error("control thread: {}", started.warning);
    deactivate_all(system, clock.now());
    stop_threads();
    sink->stop();
    return kExitFailure;
  }
  if (!started.warning.empty()) spdlog::warn("control thread: {}", started.warning);
  spdlog::info("control loop running: {} clock, period {} s, {}{}", opt.clock, config.loop.period_s,
               started.fifo ? "SCHED_FIFO " + std::to_string(rt.priority) : "normal scheduling",
               started.pinned ? ", CPU " + std::to_string(rt.cpu) : "");
  service::notify_ready();
  service::notify_status("running");

  // 6. Supervise: signals, watchdog, status lines. The wait is short enough
  // for the watchdog's pings (a quarter of WatchdogSec) to be on time.
  std::optional<service::WatchdogGate> watchdog;
  std::chrono::nanoseconds poll = std::chrono::milliseconds(100);
  if (auto timeout = service::watchdog_timeout()) {
    watchdog.emplace(*timeout, loop.cycles());
    poll = std::min(poll, watchdog->ping_period() / 2);
    const double wd_s = std::chrono::duration<double>(*timeout).count();
    if (wd_s < 4.0 * config.loop.period_s || wd_s > 20.0 * config.loop.period_s) {
      spdlog::warn("systemd watchdog {} s: expected 4..20 loop periods ({} s .. {} s)", wd_s,
                   4.0 * config.loop.period_s, 20.0 * config.loop.period_s);
    }
  }
  const bool tty = isatty(STDOUT_FILENO) == 1;
  TimeNs last_status_ns = 0;
  bool stopping = false;
  bool csv_error_logged = false;
  while (!loop_done) {
    const timespec wait{0, static_cast<long>(poll.count())};
    const int sig = sigtimedwait(&signals, nullptr, &wait);
    if ((sig == SIGTERM || sig == SIGINT) && !stopping) {
      stopping = true;
      spdlog::info("{}: controlled stop", sig == SIGTERM ? "SIGTERM" : "SIGINT");
      service::notify_stopping();
      loop.request_shutdown();
    }
    if (!bridge) {  // nobody publishes state: empty its queue so that it counts no drops
      dds::StateRecord st;
      while (channels->state.try_pop(st)) {
      }
    }
    const TimeNs now = monotonic_now_ns();
    if (watchdog && watchdog->should_ping(loop.cycles(), now)) service::notify_watchdog();
    if (!csv_error_logged) {
      if (const auto err = sink->write_error()) {
        spdlog::error("{} (the CSV log is not written any more; craned will exit {})", *err,
                      kExitOutput);
        csv_error_logged = true;
      }
    }
    if (now - last_status_ns >= 500'000'000) {
      last_status_ns = now;
      if (const auto latest = sink->latest()) {
        const std::string line = status_line(*latest);
        service::notify_status(line);
        if (opt.status) {
          std::printf(tty ? "\r%s\033[K" : "%s\n", line.c_str());
          std::fflush(stdout);
        }
      }
    }
  }
  control.join();
  if (opt.status && tty) std::printf("\n");
  if (!stopping) service::notify_stopping();

  // 7. Shut down: the loop has already disabled the drive.
  deactivate_all(system, clock.now());
  {
    const dds::StateRecord none;
    const dds::Mode last = to_dds_mode(loop.mode());
    events.post(dds::make_event(dds::EventKind::kStopping, dds::monotonic_ns(), last, last, none,
                                0.0, "craned stopping"));
  }
  stop_threads();  // the loop's last events and STOPPING, to the journal and DDS
  sink->stop();
  int exit_code = kExitOk;
  std::optional<recording::RecordingStats> record_stats;
  if (recorder) {
    recorder->stop();  // after the drivers' last call (deactivate)
    record_stats = recorder->stats();
    const auto& r = *record_stats;
    std::string by;
    for (const auto& [topic, n] : r.dropped_by_topic) {
      by += (by.empty() ? "" : ", ") + topic + " " + std::to_string(n);
    }
    if (!r.error.empty()) {
      spdlog::error("recording {}: stopped by a write error: {} ({} messages written)",
                    r.current_file, r.error, r.written);
      exit_code = kExitOutput;
    } else if (r.dropped > 0) {
      spdlog::warn("recording {}: {} messages written, {} dropped (queue full: {})", r.current_file,
                   r.written, r.dropped, by);
    } else {
      spdlog::info("recording {}: {} messages written in {} file(s), none dropped", r.current_file,
                   r.written, r.files);
    }
  }
  if (const auto err = sink->write_error()) {
    spdlog::error("{} (the CSV log is incomplete)", *err);
    exit_code = kExitOutput;
  }

  const LoopCounters& n = loop.counters();
  LoopTiming timing;
  timing.cycles = n.cycles;
  timing.overruns = n.overruns;
  timing.latency = &loop.latency();
  timing.exec = &loop.exec_time();
  timing.final_mode = loop.mode();
  timing.faults_raised = n.faults_raised;
  std::string json = summary_json(sink->summary(), timing);
  if (record_stats) {  // "record": the recording's counts, drops included
    while (!json.empty() && json.back() != '}') json.pop_back();
    if (!json.empty()) {
      json.pop_back();
      json += ",\"record\":" + recording::recording_stats_json(*record_stats) + "}";
    }
  }
  spdlog::info(
      "stopped after {} cycles: overruns {}, latency p99 {} us max {} us, exec p99 {} us "
      "max {} us; dropped: state {} events {} telemetry {} supervisor events {}; stale cycles "
      "(lost samples): swing {} ({}) scanner {} ({}) drive {} ({}); commands {} (unknown kind "
      "{}); estimator re-initialised {}, carries cut {}",
      n.cycles, n.overruns, loop.latency().percentile_us(0.99), loop.latency().max_us(),
      loop.exec_time().percentile_us(0.99), loop.exec_time().max_us(), n.state_records_dropped,
      n.event_records_dropped, n.telemetry_dropped, n.supervisor_events_dropped, n.swing_stale,
      n.swing_lost, n.scanner_stale, n.scanner_lost, n.drive_stale, n.drive_lost, n.commands,
      n.commands_invalid, n.estimator_reinitialisations, n.carries_cut);
  if (metrics_service) {
    spdlog::info("metrics: {} cycle records taken, {} dropped (queue full{})",
                 metrics_service->sink().records(), n.metrics_dropped,
                 sim_clock ? "; simulated time runs faster than the metrics thread" : "");
  }
  if (stop_monitor) {
    spdlog::info(
        "stop monitor: {} stops judged ({} short, {} late), {} abandoned (quick stop, invalid "
        "estimate), {} lost (queue full), {} region margins applied, {} resets",
        stop_monitor->stops(), stop_monitor->short_stops(), stop_monitor->late_stops(),
        n.stops_abandoned, n.stops_dropped, n.stop_margins_applied, n.stop_margins_resets);
  }
  std::string causes;
  for (int bit = 0; bit < kFaultFlagCount; ++bit) {
    const auto count = n.faults_raised[static_cast<std::size_t>(bit)];
    if (count == 0) continue;
    causes += (causes.empty() ? "" : ", ") + std::string(fault_flag_name(1u << bit)) + " " +
              std::to_string(count);
  }
  const bool latched = loop.mode() == safety::Mode::kFault || loop.mode() == safety::Mode::kEstop;
  if (latched) {
    spdlog::warn("final mode {} (latched until RESET); faults raised: {}; drive quick stops {}",
                 safety::to_string(loop.mode()), causes.empty() ? "none" : causes,
                 n.drive_quick_stops);
  } else {
    spdlog::info("final mode {}; faults raised: {}; drive quick stops {}",
                 safety::to_string(loop.mode()), causes.empty() ? "none" : causes,
                 n.drive_quick_stops);
  }
  if (const std::string err = summary_file->write(json); !err.empty()) {
    spdlog::error("{}", err);
    exit_code = kExitOutput;
  }
  if (exit_code == kExitOk && sim_clock && latched) {
    spdlog::error("the simulated run ended latched in {}: exit {}", safety::to_string(loop.mode()),
                  kExitLatched);
    exit_code = kExitLatched;
  }
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"craned: real-time servo daemon of a bridge crane"};
  Options opt;
  std::string level = "info";
  app.add_option("--config", opt.config, "configuration file (config/craned.yaml); required")
      ->check(CLI::ExistingFile);
  // Both forms: `--check-config FILE` and `--config FILE --check-config`.
  std::string check_file;
  app.add_option("--check-config", check_file,
                 "validate the configuration (FILE, else --config's) and exit (0 / 2); "
                 "nothing is started")
      ->expected(0, 1)
      ->check(CLI::ExistingFile);
  app.add_option("--clock", opt.clock, "real: CLOCK_MONOTONIC; sim: simulated time, no sleeping")
      ->check(CLI::IsMember({"real", "sim"}));
  app.add_option("--duration", opt.duration_s,
                 "run this long (s, one loop period .. 7 days), then stop as on SIGTERM");
  app.add_option("--log", opt.csv, "CSV log of every cycle");
  app.add_option("--summary", opt.summary, "JSON summary written at exit");
  app.add_flag("--status", opt.status, "print a live status line on stdout");
  app.add_option("--stop-timeout", opt.stop_timeout_s,
                 "SIGTERM: longest controlled stop (s); then the drive's quick stop, disabled at "
                 "rest or 1.5 s later; keep it 3 s below the unit's TimeoutStopSec")
      ->capture_default_str();
  app.add_option("--record", opt.record,
                 "record every driver sample, drive command, DDS command, event and cycle to "
                 "this MCAP file (docs/replay.md; the record: section rotates files instead)");
  bool no_dds = false;
  app.add_flag("--no-dds", no_dds, "do not start DDS (simulation runs)");
  app.add_option("--log-level", level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  tools::add_standard_flags(
      app, "craned",
      {{kExitOk, "a controlled stop (SIGTERM, --duration), or a valid --check-config"},
       {kExitFailure, "a start-up failure (a driver that does not activate, DDS)"},
       {kExitConfig,
        "a configuration or command-line error (file:line: key: problem); "
        "nothing was started"},
       {kExitCraneIdConflict, "another craned runs with the same dds.crane_id on the domain"},
       {kExitOutput,
        "after a controlled stop: the CSV log or the summary could not be "
        "written in full"},
       {kExitLatched, "a --clock sim run that ended latched in FAULT or ESTOP"}},
      "Starts latched in FAULT (no motion) until an operator's RESET at rest with every fault\n"
      "input clear, unless the configuration says startup.armed: true (the simulated demo).\n"
      "docs/daemon.md (/usr/share/doc/craned/daemon.md) describes every option.");
  CRANED_TOOL_PARSE(app, argc, argv);
  if (app.count("--check-config") > 0) {
    opt.check_only = true;
    if (!check_file.empty()) {
      if (!opt.config.empty() && opt.config != check_file) {
        std::fprintf(stderr, "craned: --check-config %s and --config %s name different files\n",
                     check_file.c_str(), opt.config.c_str());
        return kExitConfig;
      }
      opt.config = check_file;
    }
  }
  if (opt.config.empty()) {
    std::fprintf(stderr, "craned: --config FILE is required (or --check-config FILE)\n");
    return kExitConfig;
  }
  opt.dds = !no_dds;
  service::setup_logging("craned", spdlog::level::from_str(level));
  return run(opt);
}
