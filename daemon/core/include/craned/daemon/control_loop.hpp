// The 20 Hz real-time control loop. Each cycle, in this order:
//
//   1. read the drivers: swing encoder, trolley drive, range scanner;
//   2. judge each sample (FreshnessMonitor: late, repeated, invalid = stale)
//      and check it for plausibility;
//   3. estimate the state: x, v from the drive; theta, theta_dot from the
//      swing observer (predicted to the encoder's stamp with the forces that
//      acted, corrected with a fresh sample); each carried from its own
//      stamp to the cycle's time (DelayCompensator);
//   4. the nearest obstacle in the corridor from the newest scan (perception);
//   5. commands from DDS (RtChannels::stops first, then ::commands; each
//      answered by one verdict event, dds::CycleCommands) and the fault input (stale
//      streams, implausible values, drive not enabled, overruns in a row);
//   6. SafetyCycle::step: supervisor, nominal or braking controller -> force,
//      on the state carried on to the time this force will act (the
//      solve's start + loop.delay_compensation.actuation_delay_s);
//   7. command the drive (force), or quick-stop it when it cannot be
//      controlled (feedback lost, drive fault);
//   8. hand the cycle's StateRecord and EventRecords to the DDS publisher and
//      a CycleRecord to the telemetry thread (SpscQueue, never blocking).
//
// run() adds the timing: absolute deadlines on the LoopClock (next += period),
// wake-up latency and execution time into fixed-size histograms, overruns
// counted and re-synchronised (PeriodicSchedule); overrun_fault_count in a row
// raise the fault input, which the supervisor latches into FAULT and brakes.
//
// Shutdown (request_shutdown(), e.g. on SIGTERM): the loop issues a STOP, so
// a moving crane brakes with the braking controller; once it is at rest (or
// after shutdown_timeout_s, or at once when the drive cannot be controlled)
// the drive is disabled and run() returns.
//
// Threads: construction, start() and the stats after run() returned: the
// start-up thread. run()/step(): the control thread only; they do not
// allocate, lock, log or call DDS. request_shutdown() and cycles(): any thread.
#pragma once

#include <atomic>
#include <cstdint>

#include "craned/daemon/clock.hpp"
#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/daemon/delay_compensator.hpp"
#include "craned/daemon/latency_histogram.hpp"
#include "craned/daemon/periodic_schedule.hpp"
#include "craned/daemon/sample_monitor.hpp"
#include "craned/daemon/swing_observer.hpp"
#include "craned/daemon/telemetry.hpp"
#include "craned/dds/records.hpp"
#include "craned/dds/verdicts.hpp"

namespace craned::daemon {

struct LoopCounters {
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;
  std::uint64_t skipped_releases = 0;
  std::uint64_t state_records_dropped = 0;  ///< DDS state queue full
  std::uint64_t event_records_dropped = 0;  ///< DDS event queue full
  std::uint64_t telemetry_dropped = 0;      ///< telemetry queue full
  std::uint64_t commands = 0;               ///< taken from the command queue
  std::uint64_t swing_stale = 0;            ///< stale cycles, per stream
  std::uint64_t scanner_stale = 0;
  std::uint64_t drive_stale = 0;
};

class ControlLoop {
 public:
  /// `system`, `channels` and `telemetry` must outlive the loop. The drivers
  /// must be active before run()/step().
  ControlLoop(const DaemonConfig& config, DaemonSystem& system, dds::RtChannels& channels,
              TelemetryQueue& telemetry);

  /// Sets time zero of the loop (t_s = 0 at `epoch_ns`) and, when the config
  /// has startup.goto_m, queues that GOTO for the first cycle.
  void start(TimeNs epoch_ns);

  /// One cycle at `now_ns`; `latency_ns` (wake-up - release) is only recorded.
  /// Returns false once the shutdown sequence has disabled the drive.
  bool step(TimeNs now_ns, TimeNs latency_ns = 0);

  /// Runs cycles on `clock` until the shutdown sequence completed or, when
  /// `max_cycles` > 0, that many cycles ran (then the shutdown sequence runs
  /// to completion too). The first release is `first_release_ns`.
  void run(LoopClock& clock, TimeNs first_release_ns, std::uint64_t max_cycles = 0);

  /// Asks for the controlled stop (any thread, async-signal-safe).
  void request_shutdown() { shutdown_requested_.store(true, std::memory_order_relaxed); }
  bool shutdown_requested() const { return shutdown_requested_.load(std::memory_order_relaxed); }
  /// Completed cycles (any thread): the watchdog feeds only while it advances.
  std::uint64_t cycles() const { return cycle_count_.load(std::memory_order_relaxed); }

  /// Simulated time only: wait for room in the telemetry queue instead of
  /// dropping a record (the loop then runs as fast as the telemetry thread).
  void set_backpressure(bool on) { backpressure_ = on; }

  /// Allowed time from request_shutdown() to rest before the drive is disabled anyway.
  void set_shutdown_timeout(double seconds) {
    shutdown_timeout_ns_ = drivers::from_seconds(seconds);
  }

  const LatencyHistogram& latency() const { return latency_; }
  const LatencyHistogram& exec_time() const { return exec_; }
  const LoopCounters& counters() const { return counters_; }
  const DelayCompensator& compensator() const { return compensator_; }
  safety::Mode mode() const { return last_mode_; }
  bool drive_disabled() const { return drive_disabled_; }

 private:
  void take_commands(safety::Commands& commands, TimeNs now_ns);
  void push_event(const dds::EventRecord& e);
  void publish(const CycleRecord& rec, const safety::CycleOutput& out, TimeNs now_ns);
  void report_faults(std::uint32_t flags, TimeNs now_ns, const dds::StateRecord& at);
  void finish_cycle_timing(TimeNs wake_ns, TimeNs latency_ns, CycleRecord& rec);

  const DaemonConfig& config_;
  DaemonSystem& system_;
  dds::RtChannels& channels_;
  TelemetryQueue& telemetry_;
  SwingObserver observer_;
  FreshnessMonitor swing_monitor_;
  FreshnessMonitor scanner_monitor_;
  FreshnessMonitor drive_monitor_;
  DelayCompensator compensator_;
  PeriodicSchedule* schedule_ = nullptr;  // set while run() is active
  LoopClock* clock_ = nullptr;            // set while run() is active
  LatencyHistogram latency_;
  LatencyHistogram exec_;
  LoopCounters counters_;

  TimeNs epoch_ns_ = 0;
  TimeNs shutdown_timeout_ns_ = 15 * drivers::kNsPerSecond;
  TimeNs shutdown_started_ns_ = -1;
  bool startup_goto_pending_ = false;
  bool observer_initialised_ = false;
  bool have_theta_ = false;
  double last_theta_sample_ = 0.0;
  TimeNs observer_time_ns_ = 0;  // the swing estimate's time (the encoder's stamp)
  double x_m_ = 0.0, v_mps_ = 0.0;
  TimeNs drive_stamp_ns_ = 0;  // when x_m_, v_mps_ were sampled
  bool have_drive_sample_ = false;
  int direction_ = 1;
  drivers::RangeScan scan_;  // the newest scan (fixed size, ~6 KB)
  bool have_scan_ = false;
  bool scan_degraded_ = true;
  safety::ObstacleMeasurement obstacle_;
  bool have_target_ = false;
  double target_m_ = 0.0;
  bool quick_stopped_ = false;
  bool rearm_drive_ = false;  // a RESET arrived: fault_reset + enable the drive
  bool drive_disabled_ = false;
  bool stop_issued_ = false;
  bool backpressure_ = false;
  std::uint32_t fault_flags_ = 0;
  safety::Mode last_mode_ = safety::Mode::kIdle;
  // The commands taken this cycle, answered by one verdict each in publish().
  dds::CycleCommands cycle_commands_;
  safety::Mode mode_before_commands_ = safety::Mode::kIdle;
  std::atomic<bool> shutdown_requested_{false};
  std::atomic<std::uint64_t> cycle_count_{0};
};

/// safety::Mode -> the DDS mode (same meaning).
dds::Mode to_dds_mode(safety::Mode m);

}  // namespace craned::daemon
