// craned: the crane's real-time servo daemon.
//
//   craned --config FILE [--check-config] [--clock real|sim] [--duration S]
//          [--log run.csv] [--summary run.json] [--status] [--no-dds]
//
// Exit status: 0 after a controlled stop (or a valid --check-config), 2 for a
// configuration error (nothing was started), 1 for any other start-up failure.
//
// Threads (docs/daemon.md has the table): this main thread sets everything
// up, then waits for SIGTERM/SIGINT (blocked everywhere, taken with
// sigtimedwait), feeds the systemd watchdog while the loop's cycle counter
// advances and prints the status lines. The control thread runs
// ControlLoop::run; the telemetry thread writes the CSV and the summary; the
// DDS bridge has its publisher and command threads.
#include <signal.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "craned/daemon/clock.hpp"
#include "craned/daemon/control_loop.hpp"
#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/daemon/rt_setup.hpp"
#include "craned/daemon/run_summary.hpp"
#include "craned/daemon/telemetry_sink.hpp"
#include "craned/dds/bridge.hpp"
#include "craned/dds/participant.hpp"
#include "craned/dds/settings.hpp"
#include "craned/service/logging.hpp"
#include "craned/service/notify.hpp"
#include "craned/service/watchdog_gate.hpp"

namespace {

using namespace craned;
using namespace craned::daemon;

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitConfig = 2;

struct Options {
  std::string config;
  bool check_only = false;
  std::string clock = "real";
  double duration_s = 0.0;
  std::string csv;
  std::string summary;
  bool status = false;
  bool dds = true;
};

void deactivate_all(DaemonSystem& s, TimeNs now) {
  s.trolley_drive->deactivate(now);  // the drive first: it ends disabled
  s.range_scanner->deactivate(now);
  s.swing_sensor->deactivate(now);
}

bool activate_all(DaemonSystem& s, TimeNs now) {
  struct Step {
    const char* name;
    drivers::Driver* driver;
  };
  const Step steps[] = {{"swing_sensor", s.swing_sensor.get()},
                        {"range_scanner", s.range_scanner.get()},
                        {"trolley_drive", s.trolley_drive.get()}};
  for (const Step& step : steps) {
    const drivers::Result r = step.driver->activate(now);
    if (!r.ok) {
      spdlog::error("drivers.{}: activation failed: {}", step.name, r.message);
      deactivate_all(s, now);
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
    if (opt.clock == "sim" &&
        !(config.drivers.swing_sensor.is_sim() && config.drivers.range_scanner.is_sim() &&
          config.drivers.trolley_drive.is_sim())) {
      std::fprintf(stderr, "craned: --clock sim needs all three drivers of type sim (%s)\n",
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
  if (opt.check_only) {
    std::printf("%s: configuration OK\n", opt.config.c_str());
    return kExitOk;
  }
  const bool sim_clock = opt.clock == "sim";
  if (sim_clock && opt.duration_s <= 0.0) {
    std::fprintf(stderr, "craned: --clock sim needs --duration S\n");
    return kExitConfig;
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
  auto telemetry = std::make_unique<TelemetryQueue>();
  std::unique_ptr<dds::DdsBridge> bridge;
  if (opt.dds) {
    try {
      bridge = std::make_unique<dds::DdsBridge>(
          dds::make_bridge_config(config.dds, config.travel.x_min_m, config.travel.x_max_m),
          *channels);
    } catch (const std::exception& e) {
      spdlog::error("dds: {}", e.what());
      return kExitFailure;
    }
  }

  std::unique_ptr<TelemetrySink> sink;
  try {
    const perception::ObstacleDetector::Corridor corridor = system.detector->corridor(0.0, 1);
    SummaryAccumulator summary(config.crane, config.safety, system.world ? &*config.world : nullptr,
                               corridor.half_width_m);
    sink = std::make_unique<TelemetrySink>(*telemetry, std::move(summary), opt.csv);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return kExitFailure;
  }

  // 4. Drivers up: the drive is enabled by its activate().
  MonotonicClock real_clock;
  SimulatedClock sim_clock_source(0);
  LoopClock& clock = sim_clock ? static_cast<LoopClock&>(sim_clock_source) : real_clock;
  const TimeNs start_ns = clock.now();
  if (system.world) system.world->start(start_ns);
  if (!activate_all(system, start_ns)) return kExitFailure;

  ControlLoop loop(config, system, *channels, *telemetry);
  if (sim_clock) loop.set_backpressure(true);  // never drop telemetry in simulated time
  const TimeNs period_ns = drivers::from_seconds(config.loop.period_s);
  const TimeNs first_release = sim_clock ? start_ns : start_ns + period_ns;
  loop.start(first_release);
  const auto max_cycles =
      opt.duration_s > 0.0
          ? static_cast<std::uint64_t>(std::llround(opt.duration_s / config.loop.period_s))
          : 0;

  sink->start();
  if (bridge) bridge->start();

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
    return kExitFailure;
  }
  if (!started.warning.empty()) spdlog::warn("control thread: {}", started.warning);
  spdlog::info("control loop running: {} clock, period {} s, {}{}", opt.clock, config.loop.period_s,
               started.fifo ? "SCHED_FIFO " + std::to_string(rt.priority) : "normal scheduling",
               started.pinned ? ", CPU " + std::to_string(rt.cpu) : "");
  service::notify_ready();
  service::notify_status("running");

  // 5. Supervise: signals, watchdog, status lines.
  std::optional<service::WatchdogGate> watchdog;
  if (auto timeout = service::watchdog_timeout()) watchdog.emplace(*timeout, loop.cycles());
  const bool tty = isatty(STDOUT_FILENO) == 1;
  TimeNs last_status_ns = 0;
  bool stopping = false;
  while (!loop_done) {
    const timespec wait{0, 100'000'000};
    const int sig = sigtimedwait(&signals, nullptr, &wait);
    if ((sig == SIGTERM || sig == SIGINT) && !stopping) {
      stopping = true;
      spdlog::info("{}: controlled stop", sig == SIGTERM ? "SIGTERM" : "SIGINT");
      service::notify_stopping();
      loop.request_shutdown();
    }
    if (!bridge) {  // nobody publishes: empty the DDS queues so they do not count drops
      dds::StateRecord st;
      while (channels->state.try_pop(st)) {
      }
      dds::EventRecord ev;
      while (channels->events.try_pop(ev)) {
      }
    }
    const TimeNs now = monotonic_now_ns();
    if (watchdog && watchdog->should_ping(loop.cycles(), now)) service::notify_watchdog();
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

  // 6. Shut down: the loop has already disabled the drive.
  deactivate_all(system, clock.now());
  if (bridge) bridge->stop();
  sink->stop();

  const LoopCounters& n = loop.counters();
  LoopTiming timing;
  timing.cycles = n.cycles;
  timing.overruns = n.overruns;
  timing.latency = &loop.latency();
  timing.exec = &loop.exec_time();
  const std::string json = summary_json(sink->summary(), timing);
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
  if (!opt.summary.empty()) {
    std::ofstream out(opt.summary);
    out << json << "\n";
    if (!out) {
      spdlog::error("{}: cannot write the summary", opt.summary);
      return kExitFailure;
    }
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"craned: real-time servo daemon of a bridge crane"};
  Options opt;
  std::string level = "info";
  app.add_option("--config", opt.config, "configuration file (config/craned.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_flag("--check-config", opt.check_only, "validate the configuration and exit (0 / 2)");
  app.add_option("--clock", opt.clock, "real: CLOCK_MONOTONIC; sim: simulated time, no sleeping")
      ->check(CLI::IsMember({"real", "sim"}));
  app.add_option("--duration", opt.duration_s, "run this long (s), then stop as on SIGTERM")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--log", opt.csv, "CSV log of every cycle");
  app.add_option("--summary", opt.summary, "JSON summary written at exit");
  app.add_flag("--status", opt.status, "print a live status line on stdout");
  bool no_dds = false;
  app.add_flag("--no-dds", no_dds, "do not start DDS (simulation runs)");
  app.add_option("--log-level", level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kExitConfig;
  }
  opt.dds = !no_dds;
  service::setup_logging("craned", spdlog::level::from_str(level));
  return run(opt);
}
