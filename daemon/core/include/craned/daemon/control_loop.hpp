// The 20 Hz real-time control loop. step() is one cycle:
//
//   read      the drivers (swing encoder, trolley drive, range scanner, the
//             hoist's rope length when hoist.sensor is configured) and
//             judge each sample (FreshnessMonitor: late, repeated, invalid =
//             stale; plausibility);
//   estimate  the state (StateEstimator): x, v from the drive; theta,
//             theta_dot from the swing observer at the encoder's stamp; each
//             carried from its own stamp to the cycle's time; re-initialised
//             instead of predicted across a gap;
//   perceive  the nearest obstacle in both corridors (+x, -x) from every
//             scanner's newest scan, and which corridors are covered;
//   decide    the fault input (stale streams, implausible values, drive not
//             enabled or stopped by itself (EMCY 0x8250 / 0x8130), overruns
//             in a row, an invalid estimate, a state outside the learned
//             envelope, the controller failing controller_fault_cycles in a
//             row), the commands from DDS
//             (RtChannels::stops first, then ::commands; each answered by one
//             verdict event, dds::CycleCommands), and SafetyCycle::step:
//             supervisor, nominal or braking controller -> force, on the state
//             carried on to the time this force will act (the solve's start +
//             loop.delay_compensation.actuation_delay_s);
//   act       command the drive (force), or quick-stop it when the state or
//             the drive cannot be trusted (kFaultsQuickStop, a drive fault):
//             no controller is ever fed an invalid state (the safety cycle
//             gets the last valid one, and its force is not used); latched
//             until a RESET at rest re-arms the drive. ESTOP (IEC 60204-1
//             stop category 1): the braking controller while the state is
//             valid and the drive controllable (else the quick stop), then
//             the drive disabled at rest, until a RESET at rest. The
//             shutdown sequence;
//   publish   the cycle's StateRecord and EventRecords to the DDS publisher,
//             a CycleRecord to the telemetry thread and, with metrics on, a
//             MetricsRecord to the metrics thread (SpscQueue, never
//             blocking; metrics_record.hpp).
//
// run() adds the timing: absolute deadlines on the LoopClock (next += period),
// wake-up latency and execution time into fixed-size histograms, overruns
// counted and re-synchronised (PeriodicSchedule); overrun_fault_count in a row
// raise the fault input, which the supervisor latches into FAULT and brakes.
//
// Start: latched in FAULT (Supervisor::start_latched) unless the
// configuration says startup.armed: true (the simulated demo): no motion
// until an operator's RESET at rest with every fault input clear.
//
// Shutdown (request_shutdown(), e.g. on SIGTERM): the loop issues a STOP, so
// a moving crane brakes with the braking controller; once it is at rest (or
// when the drive's own quick stop has finished) the drive is disabled and
// run() returns. After shutdown_timeout_s without rest the drive is
// quick-stopped (never just disabled while it moves), and disabled at rest
// or kQuickStopAllowanceS later at the latest.
//
// Threads: construction, start() and the stats after run() returned: the
// start-up thread. run()/step(): the control thread only; they do not
// allocate, lock, log or call DDS. request_shutdown() and cycles(): any thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "craned/daemon/clock.hpp"
#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/daemon/delay_compensator.hpp"
#include "craned/daemon/latency_histogram.hpp"
#include "craned/daemon/loop_tap.hpp"
#include "craned/daemon/metrics_record.hpp"
#include "craned/daemon/periodic_schedule.hpp"
#include "craned/daemon/rope_length_monitor.hpp"
#include "craned/daemon/sample_monitor.hpp"
#include "craned/daemon/state_estimator.hpp"
#include "craned/daemon/stop_channels.hpp"
#include "craned/daemon/telemetry.hpp"
#include "craned/dds/records.hpp"
#include "craned/dds/verdicts.hpp"

namespace craned::daemon {

/// The trolley's position reference (CycleRecord::homing). Without a
/// homing procedure (homing.method none / offset) always kHomed.
enum class HomingState : std::uint32_t {
  kUnhomed = 0,  ///< the drive's position is relative: GOTO refused until HOME
  kHoming = 1,   ///< the drive runs its homing procedure (it moves by itself)
  kHomed = 2,    ///< x = the drive's position + homing.position_offset_m is absolute
  kFailed = 3,   ///< the last homing failed (the drive stopped; RESET, then HOME again)
};
const char* to_string(HomingState h);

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

  /// Before run(): every cycle then pushes a MetricsRecord (its timing, mode,
  /// fault inputs and a copy of the counters) to `queue` for the metrics
  /// thread; a full queue drops it and counts LoopCounters::metrics_dropped
  /// (never blocks, also with set_backpressure). nullptr (the default): none.
  void set_metrics_queue(MetricsQueue* queue) { metrics_ = queue; }

  /// Before start(): every cycle then hands its inputs from other threads,
  /// its events and its record to `tap` (the recorder, loop_tap.hpp; RT
  /// calls). nullptr (the default): none.
  void set_tap(LoopTap* tap) { tap_ = tap; }

  /// Allowed time from request_shutdown() to rest before the drive is disabled anyway.
  void set_shutdown_timeout(double seconds) {
    shutdown_timeout_ns_ = drivers::from_seconds(seconds);
  }

  const LatencyHistogram& latency() const { return latency_; }
  const LatencyHistogram& exec_time() const { return exec_; }
  const LoopCounters& counters() const { return counters_; }
  /// After a shutdown timeout the quick stop gets this long before the drive
  /// is disabled anyway.
  static constexpr double kQuickStopAllowanceS = 1.5;
  /// A RESET re-arms a stopped drive once |v| <= this x the rest velocity
  /// (its own ramp is over; the payload may still swing).
  static constexpr double kRearmSpeedFactor = 10.0;
  /// The start-up GOTO waits at most this long for a scan of every scanner.
  static constexpr double kStartupScanWaitS = 1.0;
  const DelayCompensator& compensator() const { return estimator_.compensator(); }
  const StateEstimator& estimator() const { return estimator_; }
  safety::Mode mode() const { return last_mode_; }
  HomingState homing() const { return homing_; }
  bool drive_disabled() const { return drive_disabled_; }
  /// The stop-performance monitor's queues (the monitor thread pops the
  /// stops and pushes the widened margins; StopMonitorService).
  StopChannels& stop_channels() { return stop_channels_; }

 private:
  /// This cycle's samples as read and judged.
  struct Inputs {
    drivers::SwingSample swing;
    drivers::DriveFeedback drive;
    bool swing_fresh = false;
    bool swing_implausible = false;
    bool drive_fresh = false;
    bool drive_implausible = false;
    bool drive_state_ok = false;     ///< enabled or enabling
    drivers::RopeLengthSample rope;  ///< hoist.sensor's sample (none: not configured)
    bool rope_fresh = false;
    bool rope_implausible = false;
    bool rope_outside_model = false;
  };
  /// What decide() gives act() and publish().
  struct Decision {
    std::uint32_t fault_flags = 0;
    bool estimate_ok = false;        ///< the estimate was valid: the safety cycle ran on it
    bool at_rest = false;            ///< the valid estimate is at rest
    bool rearm = false;              ///< a RESET at rest re-arms the drive this cycle
    TimeNs t_solve = 0;              ///< when the solve started (the loop's clock)
    TimeNs t_act = 0;                ///< when this cycle's force takes over
    TimeNs solve_start_wall_ns = 0;  ///< CLOCK_MONOTONIC at the solve's start (timing only)
    State state = State::Zero();     ///< what the safety cycle got (carried on to t_act)
    safety::CycleOutput out;
  };

  // The phases of step(), in order.
  Inputs read_inputs(TimeNs now_ns);
  void estimate(const Inputs& in, TimeNs now_ns);
  void perceive(const Inputs& in, TimeNs now_ns);
  Decision decide(const Inputs& in, TimeNs now_ns, CycleRecord& rec);
  bool act(const Inputs& in, const Decision& d, TimeNs now_ns, CycleRecord& rec);
  void fill_record(const Inputs& in, const Decision& d, TimeNs now_ns, CycleRecord& rec) const;

  std::uint32_t fault_input(const Inputs& in) const;
  void take_commands(safety::Commands& commands, TimeNs now_ns);
  /// The homing state from the drive's feedback and this cycle's HOME (RT).
  void update_homing(const Inputs& in, const Decision& d, const safety::Commands& commands,
                     TimeNs now_ns);
  void homing_event(dds::EventKind kind, TimeNs now_ns, double value, const char* reason);
  void push_event(const dds::EventRecord& e);
  void publish(const CycleRecord& rec, const safety::CycleOutput& out, TimeNs now_ns);
  void report_faults(std::uint32_t flags, TimeNs now_ns, const dds::StateRecord& at);
  // The stop-performance monitor's part of the cycle (allocation-free).
  void apply_stop_margins();
  void monitor_stop(const Decision& d, TimeNs now_ns);
  bool push_stop_item(const StopItem& item);  ///< false: full, dropped and counted
  /// "state outside the learned envelope: |v| = 0.312 m/s > 0.301 m/s" (the first bound exceeded).
  void envelope_text(char (&reason)[dds::kReasonMaxLength + 1], double& value) const;

  const DaemonConfig& config_;
  DaemonSystem& system_;
  dds::RtChannels& channels_;
  TelemetryQueue& telemetry_;
  MetricsQueue* metrics_ = nullptr;
  LoopTap* tap_ = nullptr;
  FreshnessMonitor swing_monitor_;
  RopeLengthMonitor rope_monitor_;  ///< used only with hoist.sensor
  FreshnessMonitor drive_monitor_;
  StateEstimator estimator_;
  PeriodicSchedule* schedule_ = nullptr;  // set while run() is active
  LoopClock* clock_ = nullptr;            // set while run() is active
  LatencyHistogram latency_;
  LatencyHistogram exec_;
  LoopCounters counters_;

  TimeNs epoch_ns_ = 0;
  TimeNs cycle_now_ns_ = 0;  // the running cycle's time (for the tap)
  TimeNs shutdown_timeout_ns_ = 15 * drivers::kNsPerSecond;
  TimeNs shutdown_started_ns_ = -1;
  bool startup_goto_pending_ = false;
  HomingState homing_ = HomingState::kHomed;
  TimeNs homing_deadline_ns_ = 0;
  bool home_requested_ = false;     // this cycle's HOME
  bool stop_for_homing_ = false;    // the reference was lost: STOP in the next cycle
  safety::Commands last_commands_;  // this cycle's commands (for the homing)
  /// One per range scanner (sized at construction): its newest scan, what
  /// was seen in it towards +x and -x, and its own freshness monitor. A
  /// scanner that is stale or blind (tripped) contributes neither obstacles
  /// nor coverage; only when every scanner has tripped is it a loop fault.
  struct ScannerState {
    drivers::RangeScan scan;  // the newest scan (fixed size, ~6 KB)
    bool have_scan = false;
    bool new_scan = false;  // scan holds a scan not seen before
    bool degraded = true;   // a corridor it looks into is too blind
    FreshnessMonitor monitor;
    std::array<safety::ObstacleMeasurement, safety::kSides> obstacles{};  // +x, -x
    std::array<std::uint64_t, safety::kSides> coverage{};                 // its masks
  };
  std::vector<ScannerState> scanners_;
  std::vector<safety::ObstacleMeasurement> fuse_buffer_;  // one per scanner (sized at start-up)
  bool have_scan_ = false;                                // some scanner has delivered a scan
  bool all_scanners_tripped() const;
  bool have_target_ = false;
  double target_m_ = 0.0;
  bool quick_stopped_ = false;          // the loop quick-stopped the drive: latched until a re-arm
  bool estop_disabled_ = false;         // ESTOP at rest: the drive disabled until a RESET
  bool drive_disabled_ = false;         // the shutdown disabled the drive for good
  TimeNs shutdown_quick_stop_ns_ = -1;  // when the shutdown timeout quick-stopped the drive
  State last_valid_state_ =
      State::Zero();  // what the safety cycle gets while the estimate is invalid
  bool estimate_seen_valid_ = false;
  std::uint64_t estimate_grace_cycles_ = 0;  // start-up: cycles before an invalid estimate faults
  int controller_failures_ = 0;              // the active controller's failed steps in a row
  bool rearmed_this_cycle_ = false;          // for the RESET's verdict
  bool stop_issued_ = false;
  bool backpressure_ = false;
  std::uint32_t fault_flags_ = 0;
  safety::Mode last_mode_ = safety::Mode::kIdle;
  // Command kinds inside the enum (a record comes from another thread: checked).
  static constexpr int kCommandKinds = static_cast<int>(dds::CommandKind::kHome) + 1;
  // The commands taken this cycle, answered by one verdict each in publish().
  dds::CycleCommands cycle_commands_;
  safety::Mode mode_before_commands_ = safety::Mode::kIdle;
  std::atomic<bool> shutdown_requested_{false};
  std::atomic<std::uint64_t> cycle_count_{0};

  // Outside the envelope: the exit bits and the state of the cycle that raised it.
  std::uint8_t envelope_exit_ = 0;
  State envelope_state_ = State::Zero();
  // The braking the stop monitor follows (from its decision to rest).
  struct StopTrack {
    bool active = false;
    double side_sign = 1.0;  ///< the braking's side frame (+1: towards +x)
    double start_m = 0.0;    ///< payload x + l sin(theta) at the decision, in that frame
    double max_m = 0.0;      ///< largest payload advance since (observed reach)
    safety::StopRecord record;
  };
  StopTrack stop_track_;
  std::uint64_t margin_reset_generation_ = 0;          ///< RESET_STOP_MARGINS applied so far
  bool margins_reset_requested_ = false;               ///< this cycle's RESET_STOP_MARGINS ...
  char margins_reset_by_[dds::kIdMaxLength + 1] = {};  ///< ... and its sender
  void reset_stop_margins(const Decision& d, TimeNs now_ns);
  StopChannels stop_channels_;
};

/// safety::Mode -> the DDS mode (same meaning).
dds::Mode to_dds_mode(safety::Mode m);
/// The record's `dds` fields (RT: allocation-free).
dds::StateRecord to_state_record(const CycleRecord& r);

}  // namespace craned::daemon
