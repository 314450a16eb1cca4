#include "craned/daemon/control_loop.hpp"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <string_view>

#include "craned/daemon/rt_setup.hpp"

namespace craned::daemon {
namespace {

using drivers::DriveState;
using safety::Mode;

double ns_to_us(TimeNs ns) {
  return static_cast<double>(ns) * 1e-3;
}

/// Appends to a fixed text buffer without allocating (truncates, keeps the NUL).
template <std::size_t N>
void append(char (&dst)[N], std::string_view text) {
  std::size_t len = 0;
  while (len < N - 1 && dst[len] != '\0') ++len;
  for (char c : text) {
    if (len >= N - 1) break;
    dst[len++] = c;
  }
  dst[len] = '\0';
}

dds::CommandKind to_dds_command(safety::Command c) {
  switch (c) {
    case safety::Command::kGoto:
      return dds::CommandKind::kGoto;
    case safety::Command::kStop:
      return dds::CommandKind::kStop;
    case safety::Command::kResume:
      return dds::CommandKind::kResume;
    case safety::Command::kEstop:
      return dds::CommandKind::kEstop;
    case safety::Command::kReset:
      return dds::CommandKind::kReset;
    case safety::Command::kNone:
      break;
  }
  return dds::CommandKind::kStop;
}

bool moving(Mode m) {
  return m == Mode::kMoving || m == Mode::kBraking;
}

}  // namespace

const char* fault_flag_text(std::uint32_t flag) {
  switch (flag) {
    case kFaultSwingStale:
      return "swing sensor stale";
    case kFaultSwingImplausible:
      return "swing angle implausible";
    case kFaultScannerStale:
      return "range scanner stale or blind";
    case kFaultDriveStale:
      return "drive feedback stale";
    case kFaultDriveImplausible:
      return "drive feedback implausible";
    case kFaultDriveState:
      return "drive not enabled";
    case kFaultOverruns:
      return "control cycle overruns in a row";
    default:
      return "fault";
  }
}

dds::Mode to_dds_mode(Mode m) {
  switch (m) {
    case Mode::kIdle:
      return dds::Mode::kIdle;
    case Mode::kMoving:
      return dds::Mode::kMoving;
    case Mode::kBraking:
      return dds::Mode::kBraking;
    case Mode::kHolding:
      return dds::Mode::kHolding;
    case Mode::kFault:
      return dds::Mode::kFault;
    case Mode::kEstop:
      return dds::Mode::kEstop;
  }
  return dds::Mode::kFault;
}

ControlLoop::ControlLoop(const DaemonConfig& config, DaemonSystem& system,
                         dds::RtChannels& channels, TelemetryQueue& telemetry)
    : config_(config),
      system_(system),
      channels_(channels),
      telemetry_(telemetry),
      observer_(config.crane, config.estimator),
      swing_monitor_(config.loop.staleness.swing_sensor),
      scanner_monitor_(config.loop.staleness.range_scanner),
      drive_monitor_(config.loop.staleness.trolley_drive),
      compensator_(config.crane, config.loop.delay_compensation) {}

void ControlLoop::start(TimeNs epoch_ns) {
  epoch_ns_ = epoch_ns;
  startup_goto_pending_ = config_.startup_goto_m.has_value();
}

void ControlLoop::push_event(const dds::EventRecord& e) {
  if (!channels_.events.try_push(e)) ++counters_.event_records_dropped;
}

void ControlLoop::take_commands(safety::Commands& commands, TimeNs now_ns) {
  if (startup_goto_pending_) {
    commands.go_to = true;
    commands.target_m = *config_.startup_goto_m;
    startup_goto_pending_ = false;
  }
  // STOP and ESTOP first, from their own queue (issue 12); every command
  // taken is answered by one verdict at the end of the cycle (publish()).
  cycle_commands_.clear();
  mode_before_commands_ = last_mode_;
  dds::CommandRecord c;
  while (channels_.stops.try_pop(c) || channels_.commands.try_pop(c)) {
    ++counters_.commands;
    cycle_commands_.add(c);
    switch (c.kind) {
      case dds::CommandKind::kGoto:
        commands.go_to = true;
        commands.target_m = c.target_m;
        break;
      case dds::CommandKind::kStop:
        commands.stop = true;
        break;
      case dds::CommandKind::kResume:
        commands.resume = true;
        break;
      case dds::CommandKind::kEstop:
        commands.estop = true;
        break;
      case dds::CommandKind::kReset:
        commands.reset = true;
        // The operator's acknowledgement also re-arms a drive that tripped or
        // was quick-stopped (never by itself); done with the actuation below.
        rearm_drive_ = !shutdown_requested();
        break;
    }
  }
  if (shutdown_requested() && !stop_issued_) {
    stop_issued_ = true;
    shutdown_started_ns_ = now_ns;
    if (moving(last_mode_) || last_mode_ == Mode::kHolding) commands.stop = true;
  }
}

void ControlLoop::report_faults(std::uint32_t flags, TimeNs now_ns, const dds::StateRecord& at) {
  const std::uint32_t raised = flags & ~fault_flags_;
  for (int bit = 0; bit < kFaultFlagCount; ++bit) {
    const std::uint32_t f = 1u << bit;
    if ((raised & f) == 0) continue;
    push_event(dds::make_event(dds::EventKind::kFault, static_cast<std::uint64_t>(now_ns), at.mode,
                               at.mode, at, 0.0, fault_flag_text(f)));
  }
  if (fault_flags_ != 0 && flags == 0) {
    push_event(dds::make_event(dds::EventKind::kFaultCleared, static_cast<std::uint64_t>(now_ns),
                               at.mode, at.mode, at, 0.0, "fault inputs cleared"));
  }
  fault_flags_ = flags;
}

void ControlLoop::publish(const CycleRecord& rec, const safety::CycleOutput& out, TimeNs now_ns) {
  dds::StateRecord s;
  s.stamp_ns = static_cast<std::uint64_t>(now_ns);
  s.cycle = rec.cycle;
  s.mode = to_dds_mode(rec.mode);
  s.x_m = rec.x_m;
  s.v_mps = rec.v_mps;
  s.theta_rad = rec.theta_rad;
  s.theta_dot_radps = rec.theta_dot_radps;
  s.force_n = rec.force_n;
  s.obstacle_present = rec.obstacle_present;
  s.obstacle_distance_m = rec.obstacle_distance_m;
  s.obstacle_velocity_mps = rec.obstacle_velocity_mps;
  s.zone_length_m = rec.zone_length_m;
  s.predicted_stop_m = rec.predicted_reach_m;
  s.target_m = rec.target_m;
  s.solve_us = static_cast<std::uint32_t>(rec.solve_us);
  s.overruns = rec.overruns;
  if (!channels_.state.try_push(s)) ++counters_.state_records_dropped;

  report_faults(rec.fault_flags, now_ns, s);

  const auto stamp = static_cast<std::uint64_t>(now_ns);
  for (const safety::Event& e : out.events) {
    switch (e.type) {
      case safety::EventType::kModeChanged:
        push_event(dds::make_event(dds::EventKind::kModeChange, stamp, to_dds_mode(e.from),
                                   to_dds_mode(e.to), s, 0.0, safety::to_string(e.to)));
        break;
      case safety::EventType::kBrakeDecision:
        push_event(dds::make_event(dds::EventKind::kBrakeDecision, stamp, s.mode, s.mode, s,
                                   e.value, "obstacle inside the danger zone"));
        break;
      case safety::EventType::kUnavoidable:
        push_event(dds::make_event(dds::EventKind::kUnavoidable, stamp, s.mode, s.mode, s, e.value,
                                   "obstacle closer than the braking reach"));
        break;
      case safety::EventType::kArrived:
        push_event(dds::make_event(dds::EventKind::kInfo, stamp, s.mode, s.mode, s, rec.target_m,
                                   "arrived at the target"));
        break;
      case safety::EventType::kCommandRejected: {
        // The supervisor's refusal becomes this command's verdict (below).
        const dds::CommandKind kind = to_dds_command(e.command);
        char reason[dds::kReasonMaxLength + 1] = {};
        append(reason, dds::to_string(kind));
        append(reason, " refused: does not apply in mode ");
        append(reason, safety::to_string(e.from));
        cycle_commands_.refuse(kind, reason);
        break;
      }
    }
  }
  cycle_commands_.finish(stamp, to_dds_mode(mode_before_commands_), s.mode, s,
                         [this](const dds::EventRecord& v) { push_event(v); });
  cycle_commands_.clear();
  if (backpressure_) {
    while (!telemetry_.try_push(rec)) sched_yield();
  } else if (!telemetry_.try_push(rec)) {
    ++counters_.telemetry_dropped;
  }
}

bool ControlLoop::step(TimeNs now_ns, TimeNs latency_ns) {
  const TimeNs wake_ns = monotonic_now_ns();  // execution time is always wall time
  const LoopConfig& lc = config_.loop;
  const PlausibilityConfig& pl = lc.plausibility;
  CycleRecord rec;
  rec.cycle = counters_.cycles;
  rec.t_s = drivers::to_seconds(now_ns - epoch_ns_);

  // 1. Read the drivers.
  const drivers::SwingSample swing = system_.swing_sensor->read(now_ns);
  const drivers::DriveFeedback drive = system_.trolley_drive->read(now_ns);
  const std::uint32_t last_scan_sequence = scan_.header.sequence;
  const bool had_scan = have_scan_;
  if (system_.range_scanner->read(now_ns, scan_)) have_scan_ = true;

  // 2. Staleness and plausibility. An implausible value is never used and is
  // a fault at once; a stale one is replaced by the estimate until the
  // stream trips.
  const double theta = swing.theta_rad;
  const bool swing_plausible =
      std::isfinite(theta) && std::abs(theta) <= pl.max_swing_rad &&
      (!have_theta_ || std::abs(theta - last_theta_sample_) <= pl.max_swing_step_rad);
  const SampleStatus swing_status =
      swing_monitor_.check(true, swing.header, now_ns, swing_plausible);
  const bool swing_fresh = swing_status == SampleStatus::kFresh;
  const bool swing_implausible =
      swing_status == SampleStatus::kInvalid && swing.header.valid && !swing_plausible;
  if (swing_fresh) {
    have_theta_ = true;
    last_theta_sample_ = theta;
  }

  const double x_low = config_.travel.x_min_m - pl.travel_margin_m;
  const double x_high = config_.travel.x_max_m + pl.travel_margin_m;
  const bool drive_plausible = std::isfinite(drive.position_m) &&
                               std::isfinite(drive.velocity_mps) &&
                               std::abs(drive.velocity_mps) <= pl.max_speed_mps &&
                               drive.position_m >= x_low && drive.position_m <= x_high;
  const SampleStatus drive_status =
      drive_monitor_.check(true, drive.header, now_ns, drive_plausible);
  const bool drive_fresh = drive_status == SampleStatus::kFresh;
  const bool drive_implausible =
      drive_status == SampleStatus::kInvalid && drive.header.valid && !drive_plausible;
  if (drive_fresh) {
    x_m_ = drive.position_m;
    v_mps_ = drive.velocity_mps;
    drive_stamp_ns_ = std::min(drive.header.stamp_ns, now_ns);
    have_drive_sample_ = true;
    compensator_.record_drive_sample(drive_stamp_ns_, x_m_, v_mps_);
  }
  const bool drive_state_ok =
      drive.state == DriveState::kEnabled || drive.state == DriveState::kEnabling;

  // 3. Estimate theta, theta_dot at the encoder's stamp: predict over the
  // forces that acted since the last sample, correct with the fresh one.
  // Then the state at the cycle's time: x, v carried from the drive's
  // stamp, theta, theta_dot from the encoder's (DelayCompensator).
  if (swing_fresh) {
    const TimeNs stamp = std::min(swing.header.stamp_ns, now_ns);
    if (!observer_initialised_) {
      observer_.reset(theta, 0.0);
      observer_initialised_ = true;
    } else if (stamp > observer_time_ns_) {
      compensator_.for_each_piece(observer_time_ns_, stamp, [this](double dt_s, double force_n) {
        observer_.predict(dt_s, force_n);
      });
      observer_.correct(theta);
    } else {
      observer_.correct(theta);  // same stamp as before: no time to predict over
    }
    observer_time_ns_ = std::max(stamp, observer_time_ns_);
  }
  const State estimate =
      make_state(x_m_, v_mps_, observer_.theta_rad(), observer_.theta_dot_radps());
  const TimeNs drive_time = have_drive_sample_ ? drive_stamp_ns_ : now_ns;
  const TimeNs swing_time = observer_initialised_ ? observer_time_ns_ : now_ns;
  const State state = compensator_.align(estimate, drive_time, swing_time, now_ns);

  // 4. The obstacle from the newest scan (detected once per new scan).
  if (std::abs(v_mps_) > 1e-3) direction_ = v_mps_ > 0.0 ? 1 : -1;
  if (have_target_) direction_ = target_m_ >= x_m_ ? 1 : -1;
  const bool new_scan = have_scan_ && (!had_scan || scan_.header.sequence != last_scan_sequence);
  bool scan_usable = true;
  if (have_scan_) {
    if (new_scan) {
      const perception::ObstacleMeasurement m =
          system_.detector->detect(scan_, state(kTheta), direction_);
      scan_degraded_ = m.degraded;
      obstacle_.present = m.present;
      obstacle_.distance_m = m.distance_m;
      obstacle_.stamp_s = drivers::to_seconds(m.stamp_ns - epoch_ns_);
      // Where the trolley was when the scan was taken (not extrapolated
      // back at today's speed: that is wrong while it brakes).
      obstacle_.trolley_x_m =
          have_drive_sample_
              ? compensator_.trolley_x_at(m.stamp_ns, now_ns, state(kX), state(kV))
              : state(kX);
    }
    scan_usable = !scan_degraded_;
  }
  scanner_monitor_.check(have_scan_, scan_.header, now_ns, scan_usable);

  // 5. Fault input and commands.
  std::uint32_t flags = 0;
  if (swing_monitor_.tripped()) flags |= kFaultSwingStale;
  if (swing_implausible) flags |= kFaultSwingImplausible;
  if (scanner_monitor_.tripped()) flags |= kFaultScannerStale;
  if (drive_monitor_.tripped()) flags |= kFaultDriveStale;
  if (drive_implausible) flags |= kFaultDriveImplausible;
  if (!drive_state_ok && !drive_disabled_) flags |= kFaultDriveState;
  if (schedule_ != nullptr && schedule_->consecutive_overruns() >= lc.overrun_fault_count) {
    flags |= kFaultOverruns;
  }

  // 6. The safety cycle: supervisor and controllers, on the state the
  // trolley will be in when this cycle's force takes over (t_act).
  safety::CycleInput in;
  const TimeNs t_solve = clock_ != nullptr ? std::max(clock_->now(), now_ns) : now_ns;
  const TimeNs t_act = compensator_.enabled() ? compensator_.acting_time(t_solve) : now_ns;
  in.t_s = drivers::to_seconds(t_act - epoch_ns_);
  in.state = compensator_.carry(state, now_ns, t_act);
  in.obstacle = obstacle_;
  in.fault = flags != 0;
  take_commands(in.commands, now_ns);

  const TimeNs solve_start = monotonic_now_ns();
  const safety::CycleOutput out = system_.safety->step(in);
  rec.solve_us = ns_to_us(monotonic_now_ns() - solve_start);
  last_mode_ = out.mode;
  have_target_ = out.has_target && moving(out.mode);
  target_m_ = out.target_m;

  // 7. The drive. When it can no longer be controlled (feedback lost or
  // implausible, tripped), it stops on its own quick-stop ramp.
  const bool uncontrollable = (flags & (kFaultDriveStale | kFaultDriveImplausible)) != 0 ||
                              drive.state == DriveState::kFault;
  double commanded = 0.0;
  bool commanding = false;
  if (!drive_disabled_) {
    if (rearm_drive_) {
      rearm_drive_ = false;
      system_.trolley_drive->fault_reset(now_ns);
      system_.trolley_drive->enable(now_ns);
      quick_stopped_ = false;
    } else if (uncontrollable && !quick_stopped_) {
      system_.trolley_drive->quick_stop(now_ns);
      quick_stopped_ = true;
    } else if (!quick_stopped_ && drive_state_ok) {
      system_.trolley_drive->command_force(now_ns, out.force_n);
      commanded = out.force_n;
      commanding = true;
      rec.command_us = ns_to_us(monotonic_now_ns() - solve_start);
    }
  }
  // What acts next: our force, or whatever the drive does by itself.
  compensator_.record(t_solve, commanding ? commanded : (drive_fresh ? drive.force_n : 0.0));

  // Shutdown: disable the drive once the crane is at rest (or it is
  // quick-stopping by itself and has finished, or the time is up).
  const bool at_rest = config_.safety.rest.at_rest(config_.crane, state);
  bool keep_running = true;
  if (shutdown_requested() && !drive_disabled_) {
    const bool braked = at_rest && !moving(out.mode);
    const bool ramp_done =
        quick_stopped_ && (drive.state == DriveState::kDisabled ||
                           drive.state == DriveState::kFault || drive_monitor_.tripped());
    const bool timed_out = now_ns - shutdown_started_ns_ >= shutdown_timeout_ns_;
    if (braked || ramp_done || timed_out) {
      system_.trolley_drive->disable(now_ns);
      drive_disabled_ = true;
      keep_running = false;
    }
  }

  // 8. Hand the cycle to the other threads.
  rec.mode = out.mode;
  rec.x_m = state(kX);
  rec.v_mps = state(kV);
  rec.theta_rad = state(kTheta);
  rec.theta_dot_radps = state(kThetaDot);
  rec.theta_measured_rad = theta;
  rec.force_n = commanded;
  rec.braking_started = out.braking_started;
  rec.obstacle_present = out.obstacle_present;
  rec.obstacle_distance_m = out.obstacle_distance_m;
  rec.obstacle_velocity_mps = out.obstacle_velocity_mps;
  rec.zone_length_m = out.zone_length_m;
  rec.x_d_m = out.x_d_m;
  rec.predicted_reach_m = out.predicted_reach_m;
  rec.has_target = out.has_target;
  rec.target_m = out.target_m;
  rec.at_rest = at_rest;
  rec.fault_flags = flags;
  rec.drive_age_ms = drivers::to_seconds(now_ns - drive_time) * 1e3;
  rec.swing_age_ms = drivers::to_seconds(now_ns - swing_time) * 1e3;
  rec.lead_ms = drivers::to_seconds(t_act - now_ns) * 1e3;
  rec.overruns = counters_.overruns;
  if (system_.world) {
    const State& truth = system_.world->state_at(now_ns);
    rec.has_truth = true;
    rec.world_t_s = system_.world->seconds_since_epoch(now_ns);
    rec.true_x_m = truth(kX);
    rec.true_v_mps = truth(kV);
    rec.true_theta_rad = truth(kTheta);
    rec.true_theta_dot_radps = truth(kThetaDot);
  }
  counters_.swing_stale = swing_monitor_.stale_total();
  counters_.scanner_stale = scanner_monitor_.stale_total();
  counters_.drive_stale = drive_monitor_.stale_total();

  const TimeNs exec_ns = monotonic_now_ns() - wake_ns;
  rec.latency_us = ns_to_us(latency_ns);
  rec.exec_us = ns_to_us(exec_ns);
  latency_.add(latency_ns);
  exec_.add(exec_ns);
  publish(rec, out, now_ns);

  ++counters_.cycles;
  cycle_count_.store(counters_.cycles, std::memory_order_relaxed);
  return keep_running;
}

void ControlLoop::run(LoopClock& clock, TimeNs first_release_ns, std::uint64_t max_cycles) {
  prefault_stack(config_.loop.stack_prefault_bytes);
  PeriodicSchedule schedule(drivers::from_seconds(config_.loop.period_s), first_release_ns);
  schedule_ = &schedule;
  clock_ = &clock;
  while (true) {
    clock.sleep_until(schedule.deadline());
    const TimeNs now = clock.now();
    const TimeNs release = schedule.deadline();
    if (!step(now, now - release)) break;
    const TimeNs end = clock.now();
    if (schedule.finish_cycle(end)) {
      const TimeNs late = end - (release + schedule.period());
      dds::StateRecord at;
      at.mode = to_dds_mode(last_mode_);
      at.x_m = x_m_;
      at.v_mps = v_mps_;
      push_event(dds::make_event(dds::EventKind::kOverrun, static_cast<std::uint64_t>(end), at.mode,
                                 at.mode, at, drivers::to_seconds(late),
                                 "control cycle overran its period"));
    }
    counters_.overruns = schedule.overruns();
    counters_.skipped_releases = schedule.skipped_releases();
    if (max_cycles > 0 && counters_.cycles >= max_cycles) request_shutdown();
  }
  schedule_ = nullptr;
  clock_ = nullptr;
}

}  // namespace craned::daemon
