#include "craned/daemon/control_loop.hpp"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <string_view>

#include "craned/daemon/rt_setup.hpp"
#include "craned/rt/fixed_text.hpp"

namespace craned::daemon {
namespace {

using drivers::DriveState;
using safety::Mode;

double ns_to_us(TimeNs ns) {
  return static_cast<double>(ns) * 1e-3;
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

namespace {
/// Field by field, as the table says; the mode mapped to the DDS enum.
struct ToStateRecord {
  template <class T>
  void operator()(T& out, const T& in) const {
    out = in;
  }
  void operator()(dds::Mode& out, safety::Mode in) const { out = to_dds_mode(in); }
};
}  // namespace

dds::StateRecord to_state_record(const CycleRecord& r) {
  dds::StateRecord s;
  records::copy_dds_fields(s, r, ToStateRecord{});
  return s;
}

ControlLoop::ControlLoop(const DaemonConfig& config, DaemonSystem& system,
                         dds::RtChannels& channels, TelemetryQueue& telemetry)
    : config_(config),
      system_(system),
      channels_(channels),
      telemetry_(telemetry),
      swing_monitor_(config.loop.staleness.swing_sensor),
      scanner_monitor_(config.loop.staleness.range_scanner),
      drive_monitor_(config.loop.staleness.trolley_drive),
      estimator_(config.crane, config.estimator, config.loop.delay_compensation,
                 StateEstimatorLimits::from_staleness(config.loop.period_s,
                                                      config.loop.staleness.swing_sensor,
                                                      config.loop.staleness.trolley_drive)) {}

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
    const int kind = static_cast<int>(c.kind);
    if (kind < 0 || kind >= kCommandKinds) {
      // The validator lets no such record through; if one comes anyway (a
      // defect on the other thread), it is answered and never acted on.
      ++counters_.commands_invalid;
      dds::StateRecord at;
      at.mode = to_dds_mode(last_mode_);
      dds::EventRecord r = dds::make_event(dds::EventKind::kCommandRejected,
                                           static_cast<std::uint64_t>(now_ns), at.mode, at.mode,
                                           at, static_cast<double>(kind), "unknown command kind");
      r.command_sequence = c.sequence;
      for (std::size_t i = 0; i < sizeof r.command_sender; ++i) r.command_sender[i] = c.sender[i];
      r.command_sender[sizeof r.command_sender - 1] = '\0';
      push_event(r);
      continue;
    }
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
  const dds::StateRecord s = to_state_record(rec);
  if (!channels_.state.try_push(s)) ++counters_.state_records_dropped;

  report_faults(rec.fault_flags, now_ns, s);

  const auto stamp = static_cast<std::uint64_t>(now_ns);
  for (const safety::Event& e : out.events) {
    switch (e.type) {
      case safety::EventType::kModeChange:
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
        rt::append_text(reason, dds::to_string(kind));
        rt::append_text(reason, " refused: does not apply in mode ");
        rt::append_text(reason, safety::to_string(e.from));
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

// 1. Read the drivers and judge each sample. An implausible value is never
// used and is a fault at once; a stale one is replaced by the estimate until
// the stream trips.
ControlLoop::Inputs ControlLoop::read_inputs(TimeNs now_ns) {
  const PlausibilityConfig& pl = config_.loop.plausibility;
  Inputs in;
  in.swing = system_.swing_sensor->read(now_ns);
  in.drive = system_.trolley_drive->read(now_ns);
  const std::uint32_t last_scan_sequence = scan_.header.sequence;
  const bool had_scan = have_scan_;
  if (system_.range_scanner->read(now_ns, scan_)) have_scan_ = true;
  in.new_scan = have_scan_ && (!had_scan || scan_.header.sequence != last_scan_sequence);

  const double theta = in.swing.theta_rad;
  const bool swing_plausible = std::isfinite(theta) && std::abs(theta) <= pl.max_swing_rad &&
                               estimator_.swing_step_plausible(theta, pl.max_swing_step_rad);
  const SampleStatus swing_status =
      swing_monitor_.check(true, in.swing.header, now_ns, swing_plausible);
  in.swing_fresh = swing_status == SampleStatus::kFresh;
  in.swing_implausible =
      swing_status == SampleStatus::kInvalid && in.swing.header.valid && !swing_plausible;

  const drivers::DriveFeedback& drive = in.drive;
  const double x_low = config_.travel.x_min_m - pl.travel_margin_m;
  const double x_high = config_.travel.x_max_m + pl.travel_margin_m;
  const bool drive_plausible = std::isfinite(drive.position_m) &&
                               std::isfinite(drive.velocity_mps) &&
                               std::abs(drive.velocity_mps) <= pl.max_speed_mps &&
                               drive.position_m >= x_low && drive.position_m <= x_high;
  const SampleStatus drive_status =
      drive_monitor_.check(true, drive.header, now_ns, drive_plausible);
  in.drive_fresh = drive_status == SampleStatus::kFresh;
  in.drive_implausible =
      drive_status == SampleStatus::kInvalid && drive.header.valid && !drive_plausible;
  in.drive_state_ok = drive.state == DriveState::kEnabled || drive.state == DriveState::kEnabling;
  return in;
}

// 2. Estimate the state at the cycle's time (StateEstimator).
void ControlLoop::estimate(const Inputs& in, TimeNs now_ns) {
  estimator_.update(now_ns, in.swing, in.swing_fresh, in.drive, in.drive_fresh);
}

// 3. The obstacle from the newest scan (detected once per new scan).
void ControlLoop::perceive(const Inputs& in, TimeNs now_ns) {
  const State& state = estimator_.state();
  const double v = estimator_.sampled_v_mps();
  if (std::abs(v) > 1e-3) direction_ = v > 0.0 ? 1 : -1;
  if (have_target_) direction_ = target_m_ >= estimator_.sampled_x_m() ? 1 : -1;
  bool scan_usable = true;
  if (have_scan_) {
    if (in.new_scan) {
      const perception::ObstacleDetection m =
          system_.detector->detect(scan_, state(kTheta), direction_);
      scan_degraded_ = m.degraded;
      obstacle_.present = m.present;
      obstacle_.distance_m = m.distance_m;
      obstacle_.stamp_s = drivers::to_seconds(m.stamp_ns - epoch_ns_);
      // Where the trolley was when the scan was taken (not extrapolated
      // back at today's speed: that is wrong while it brakes).
      obstacle_.trolley_x_m = estimator_.trolley_x_at(m.stamp_ns);
    }
    scan_usable = !scan_degraded_;
  }
  scanner_monitor_.check(have_scan_, scan_.header, now_ns, scan_usable);
}

std::uint32_t ControlLoop::fault_input(const Inputs& in) const {
  std::uint32_t flags = 0;
  if (swing_monitor_.tripped()) flags |= kFaultSwingStale;
  if (in.swing_implausible) flags |= kFaultSwingImplausible;
  if (scanner_monitor_.tripped()) flags |= kFaultScannerStale;
  if (drive_monitor_.tripped()) flags |= kFaultDriveStale;
  if (in.drive_implausible) flags |= kFaultDriveImplausible;
  if (!in.drive_state_ok && !drive_disabled_) flags |= kFaultDriveState;
  if (schedule_ != nullptr &&
      schedule_->consecutive_overruns() >= config_.loop.overrun_fault_count) {
    flags |= kFaultOverruns;
  }
  return flags;
}

// 4. The fault input, the commands and the safety cycle: supervisor and
// controllers, on the state the trolley will be in when this cycle's force
// takes over (t_act).
ControlLoop::Decision ControlLoop::decide(const Inputs& inputs, TimeNs now_ns, CycleRecord& rec) {
  Decision d;
  d.fault_flags = fault_input(inputs);
  safety::CycleInput in;
  d.t_solve = clock_ != nullptr ? std::max(clock_->now(), now_ns) : now_ns;
  d.t_act = estimator_.compensator().enabled()
                ? estimator_.compensator().acting_time(d.t_solve)
                : now_ns;
  in.t_s = drivers::to_seconds(d.t_act - epoch_ns_);
  in.state = estimator_.state_at(d.t_act);
  in.obstacle = obstacle_;
  in.fault = d.fault_flags != 0;
  take_commands(in.commands, now_ns);

  d.solve_start_wall_ns = monotonic_now_ns();
  d.out = system_.safety->step(in);
  rec.solve_us = ns_to_us(monotonic_now_ns() - d.solve_start_wall_ns);
  last_mode_ = d.out.mode;
  have_target_ = d.out.has_target && moving(d.out.mode);
  target_m_ = d.out.target_m;
  return d;
}

// 5. The drive. When it can no longer be controlled (feedback lost or
// implausible, tripped), it stops on its own quick-stop ramp. Then the
// shutdown sequence. Returns false once the drive is disabled for good.
bool ControlLoop::act(const Inputs& in, const Decision& d, TimeNs now_ns, CycleRecord& rec) {
  const drivers::DriveFeedback& drive = in.drive;
  const bool uncontrollable = (d.fault_flags & (kFaultDriveStale | kFaultDriveImplausible)) != 0 ||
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
    } else if (!quick_stopped_ && in.drive_state_ok) {
      // The command is of the crane's drive kind (crane.drive.mode): a force
      // (CiA 402 CST) or the speed setpoint of the drive's speed loop (CSV).
      if (d.out.command_kind == CommandKind::kVelocity) {
        system_.trolley_drive->command_velocity(now_ns, d.out.force_n);
      } else {
        system_.trolley_drive->command_force(now_ns, d.out.force_n);
      }
      commanded = d.out.force_n;
      commanding = true;
      rec.command_us = ns_to_us(monotonic_now_ns() - d.solve_start_wall_ns);
    }
  }
  rec.force_n = commanded;
  // What acts next: our force, or whatever the drive does by itself.
  // (The estimator's model takes the drive's input: with a speed-controlled
  // drive the setpoint, and a drive that acts by itself is taken as holding
  // its present speed.)
  const bool speed_drive = d.out.command_kind == CommandKind::kVelocity;
  const double acting_by_itself = !in.drive_fresh ? 0.0
                                  : speed_drive   ? drive.velocity_mps
                                                  : drive.force_n;
  estimator_.record_force(d.t_solve, commanding ? commanded : acting_by_itself);

  // Shutdown: disable the drive once the crane is at rest (or it is
  // quick-stopping by itself and has finished, or the time is up).
  rec.at_rest = config_.safety.rest.at_rest(config_.crane, estimator_.state());
  if (!shutdown_requested() || drive_disabled_) return true;
  const bool braked = rec.at_rest && !moving(d.out.mode);
  const bool ramp_done =
      quick_stopped_ && (drive.state == DriveState::kDisabled ||
                         drive.state == DriveState::kFault || drive_monitor_.tripped());
  const bool timed_out = now_ns - shutdown_started_ns_ >= shutdown_timeout_ns_;
  if (braked || ramp_done || timed_out) {
    system_.trolley_drive->disable(now_ns);
    drive_disabled_ = true;
    return false;
  }
  return true;
}

void ControlLoop::fill_record(const Inputs& in, const Decision& d, TimeNs now_ns,
                              CycleRecord& rec) const {
  const safety::CycleOutput& out = d.out;
  const State& state = estimator_.state();
  rec.stamp_ns = static_cast<std::uint64_t>(now_ns);
  rec.mode = out.mode;
  rec.estimate_valid = estimator_.valid();
  rec.x_m = state(kX);
  rec.v_mps = state(kV);
  rec.theta_rad = state(kTheta);
  rec.theta_dot_radps = state(kThetaDot);
  rec.theta_measured_rad = in.swing.theta_rad;
  rec.braking_started = out.braking_started;
  rec.obstacle_present = out.obstacle_present;
  rec.obstacle_distance_m = out.obstacle_distance_m;
  rec.obstacle_velocity_mps = out.obstacle_velocity_mps;
  rec.obstacle_gated = out.obstacle_gated;
  rec.zone_length_m = out.zone_length_m;
  rec.x_d_m = out.x_d_m;
  rec.predicted_reach_m = out.predicted_reach_m;
  rec.predicted_stop_time_s = out.predicted_stop_time_s;
  rec.in_envelope = out.in_envelope;
  rec.controller_ok = out.controller_ok;
  rec.actuation = static_cast<std::uint32_t>(out.actuation);
  rec.brake_reason = static_cast<std::uint32_t>(out.reason);
  rec.qp_iterations = static_cast<std::uint32_t>(std::max(out.qp_iterations, 0));
  rec.has_target = out.has_target;
  rec.target_m = out.target_m;
  rec.fault_flags = d.fault_flags;
  rec.drive_age_ms = drivers::to_seconds(now_ns - estimator_.drive_time()) * 1e3;
  rec.swing_age_ms = drivers::to_seconds(now_ns - estimator_.swing_time()) * 1e3;
  rec.lead_ms = drivers::to_seconds(d.t_act - now_ns) * 1e3;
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
}

bool ControlLoop::step(TimeNs now_ns, TimeNs latency_ns) {
  const TimeNs wake_ns = monotonic_now_ns();  // execution time is always wall time
  CycleRecord rec;
  rec.cycle = counters_.cycles;
  rec.t_s = drivers::to_seconds(now_ns - epoch_ns_);

  const Inputs in = read_inputs(now_ns);
  estimate(in, now_ns);
  perceive(in, now_ns);
  const Decision d = decide(in, now_ns, rec);
  const bool keep_running = act(in, d, now_ns, rec);
  fill_record(in, d, now_ns, rec);

  counters_.swing_stale = swing_monitor_.stale_total();
  counters_.scanner_stale = scanner_monitor_.stale_total();
  counters_.drive_stale = drive_monitor_.stale_total();
  counters_.swing_lost = swing_monitor_.lost_total();
  counters_.scanner_lost = scanner_monitor_.lost_total();
  counters_.drive_lost = drive_monitor_.lost_total();
  counters_.estimator_reinitialisations = estimator_.reinitialisations();
  counters_.carries_cut = estimator_.compensator().horizon_limited();
  counters_.supervisor_events_dropped += static_cast<std::uint64_t>(d.out.events.dropped);
  const TimeNs exec_ns = monotonic_now_ns() - wake_ns;
  rec.latency_us = ns_to_us(latency_ns);
  rec.exec_us = ns_to_us(exec_ns);
  latency_.add(latency_ns);
  exec_.add(exec_ns);
  publish(rec, d.out, now_ns);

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
      at.x_m = estimator_.sampled_x_m();
      at.v_mps = estimator_.sampled_v_mps();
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
