#include "craned/daemon/control_loop.hpp"

#include <sched.h>

#include <algorithm>
#include <charconv>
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

/// `v` with `decimals` digits after the point (no allocation).
template <std::size_t N>
void append_fixed(char (&dst)[N], double v, int decimals) {
  char tmp[32];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, v, std::chars_format::fixed, decimals);
  rt::append_text(
      dst, std::string_view(tmp, r.ec == std::errc() ? static_cast<std::size_t>(r.ptr - tmp) : 0u));
}

}  // namespace

namespace {
// The loop's exact reason for a refused command (the verdict's text):
// "RESUME refused: corridor clear for 0.40 s of 2.00 s", "RESET refused: not
// at rest (v = 0.120 m/s, swing = 0.0100 rad)", ...
template <std::size_t N>
void refusal_text(char (&reason)[N], const safety::Event& e, const CycleRecord& rec) {
  rt::append_text(reason, safety::to_string(e.command));
  rt::append_text(reason, " refused: ");
  switch (e.refusal) {
    case safety::Refusal::kNotInMode:
      rt::append_text(reason, "does not apply in mode ");
      rt::append_text(reason, safety::to_string(e.from));
      break;
    case safety::Refusal::kTripped:
      rt::append_text(reason, safety::to_string(e.from));
      rt::append_text(reason, " took over in this cycle");
      break;
    case safety::Refusal::kLatched:
      rt::append_text(reason, "latched in ");
      rt::append_text(reason, safety::to_string(e.from));
      rt::append_text(reason, "; RESET at rest first");
      break;
    case safety::Refusal::kNotAtRest:
      if (!rec.estimate_valid) {
        rt::append_text(reason, "the state estimate is invalid, rest cannot be shown");
        break;
      }
      rt::append_text(reason, "not at rest (v = ");
      append_fixed(reason, rec.v_mps, 3);
      rt::append_text(reason, " m/s, swing = ");
      append_fixed(reason, rec.theta_rad, 4);
      rt::append_text(reason, " rad)");
      break;
    case safety::Refusal::kFaultPresent: {
      rt::append_text(reason, "the fault is still present: ");
      bool first = true;
      for (int bit = 0; bit < kFaultFlagCount; ++bit) {
        const std::uint32_t f = 1u << bit;
        if ((rec.fault_flags & f) == 0) continue;
        if (!first) rt::append_text(reason, "; ");
        rt::append_text(reason, fault_flag_text(f));
        first = false;
      }
      if (first) rt::append_text(reason, "fault input set");
      break;
    }
    case safety::Refusal::kNotClearLongEnough:
      rt::append_text(reason, "corridor clear for ");
      append_fixed(reason, e.value, 2);
      rt::append_text(reason, " s of ");
      append_fixed(reason, e.value2, 2);
      rt::append_text(reason, " s");
      break;
    case safety::Refusal::kNotCovered:
      rt::append_text(reason, "no usable scanner covers the corridor towards ");
      rt::append_text(reason, e.value < 0.0 ? "-x" : "+x");
      rt::append_text(reason, " out to the look-ahead");
      break;
  }
}
}  // namespace

const char* to_string(HomingState h) {
  switch (h) {
    case HomingState::kUnhomed:
      return "unhomed";
    case HomingState::kHoming:
      return "homing";
    case HomingState::kHomed:
      return "homed";
    case HomingState::kFailed:
      return "homing_failed";
  }
  return "unhomed";
}

const char* fault_flag_name(std::uint32_t flag) {
  switch (flag) {
    case kFaultSwingStale:
      return "swing_stale";
    case kFaultSwingImplausible:
      return "swing_implausible";
    case kFaultScannerStale:
      return "scanner_stale";
    case kFaultDriveStale:
      return "drive_stale";
    case kFaultDriveImplausible:
      return "drive_implausible";
    case kFaultDriveState:
      return "drive_state";
    case kFaultOverruns:
      return "overruns";
    case kFaultEstimateInvalid:
      return "estimate_invalid";
    case kFaultController:
      return "controller";
    case kFaultDriveCommandTimeout:
      return "drive_command_timeout";
    case kFaultDriveHeartbeat:
      return "drive_heartbeat";
    case kFaultOutsideEnvelope:
      return "outside_envelope";
    case kFaultRopeStale:
      return "rope_stale";
    case kFaultRopeImplausible:
      return "rope_implausible";
    case kFaultRopeOutsideModel:
      return "rope_outside_model";
    default:
      return "fault";
  }
}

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
    case kFaultEstimateInvalid:
      return "state estimate invalid (not finite or too old)";
    case kFaultController:
      return "controller failed cycles in a row";
    case kFaultDriveCommandTimeout:
      return "drive stopped itself: command timeout (EMCY 0x8250)";
    case kFaultDriveHeartbeat:
      return "drive stopped itself: heartbeat lost (EMCY 0x8130)";
    case kFaultOutsideEnvelope:
      return "state outside the learned envelope";
    case kFaultRopeStale:
      return "rope length sensor stale";
    case kFaultRopeImplausible:
      return "rope length implausible";
    case kFaultRopeOutsideModel:
      return "rope length outside the learned model";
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
      rope_monitor_(
          rope_length_limits(config.crane, config.hoist.margin_m, config.hoist.covered_tolerance_m),
          config.hoist.staleness),
      drive_monitor_(config.loop.staleness.trolley_drive),
      estimator_(config.crane, config.estimator, config.loop.delay_compensation,
                 StateEstimatorLimits::from_staleness(config.loop.period_s,
                                                      config.loop.staleness.swing_sensor,
                                                      config.loop.staleness.trolley_drive)) {
  // Before the first valid estimate an invalid one is a fault only after the
  // streams had the time their monitors allow them.
  const auto& st = config.loop.staleness;
  estimate_grace_cycles_ = static_cast<std::uint64_t>(
      std::max(st.swing_sensor.max_stale_cycles, st.trolley_drive.max_stale_cycles) + 1);
  scanners_.resize(system_.range_scanners.size());
  fuse_buffer_.resize(scanners_.size());
  for (ScannerState& k : scanners_)
    k.monitor = FreshnessMonitor(config.loop.staleness.range_scanner);
  // A drive that needs homing is unhomed at every start of craned (its
  // reference does not survive a re-activation).
  homing_ = config.homing.required() ? HomingState::kUnhomed : HomingState::kHomed;
}

bool ControlLoop::all_scanners_tripped() const {
  for (const ScannerState& k : scanners_) {
    if (!k.monitor.tripped()) return false;
  }
  return true;
}

void ControlLoop::start(TimeNs epoch_ns) {
  epoch_ns_ = epoch_ns;
  if (tap_ != nullptr) tap_->started(epoch_ns);
  if (config_.startup_armed) {
    startup_goto_pending_ = config_.startup_goto_m.has_value();
  } else {
    // No motion after a start or a restart until an operator's RESET.
    system_.safety->start_latched();
    last_mode_ = Mode::kFault;
    startup_goto_pending_ = false;
  }
}

void ControlLoop::push_event(const dds::EventRecord& e) {
  if (tap_ != nullptr) tap_->event(e);
  if (!channels_.events.try_push(e)) ++counters_.event_records_dropped;
}

void ControlLoop::take_commands(safety::Commands& commands, TimeNs now_ns) {
  // The start-up GOTO waits for a scan of every scanner (one with latency
  // or a longer period comes later): until then its direction may not be
  // covered, and it would be refused (craned/safety/safety_cycle.hpp); a
  // scanner that never delivers holds it back at most kStartupScanWaitS.
  bool every_scan = true;
  for (const ScannerState& k : scanners_) every_scan = every_scan && k.have_scan;
  if (startup_goto_pending_ && have_scan_ && homing_ == HomingState::kHomed &&
      (every_scan || now_ns - epoch_ns_ >= drivers::from_seconds(kStartupScanWaitS))) {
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
    if (tap_ != nullptr) tap_->command(now_ns, c);
    const int kind = static_cast<int>(c.kind);
    if (kind < 0 || kind >= kCommandKinds) {
      // The validator lets no such record through; if one comes anyway (a
      // defect on the other thread), it is answered and never acted on.
      ++counters_.commands_invalid;
      dds::StateRecord at;
      at.mode = to_dds_mode(last_mode_);
      dds::EventRecord r =
          dds::make_event(dds::EventKind::kCommandRejected, static_cast<std::uint64_t>(now_ns),
                          at.mode, at.mode, at, static_cast<double>(kind), "unknown command kind");
      r.command_sequence = c.sequence;
      for (std::size_t i = 0; i < sizeof r.command_sender; ++i) r.command_sender[i] = c.sender[i];
      r.command_sender[sizeof r.command_sender - 1] = '\0';
      push_event(r);
      continue;
    }
    cycle_commands_.add(c);
    switch (c.kind) {
      case dds::CommandKind::kGoto:
        if (homing_ != HomingState::kHomed) {
          // No positioning on a relative position: the travel limits and the
          // target mean nothing until the trolley is homed.
          char reason[dds::kReasonMaxLength + 1] = {};
          rt::append_text(reason, "GOTO refused: the trolley is not homed (homing: ");
          rt::append_text(reason, to_string(homing_));
          rt::append_text(reason, homing_ == HomingState::kHoming
                                      ? "); wait for the homing to finish)"
                                      : "); send HOME first (docs/drivers.md, Homing)");
          cycle_commands_.refuse(dds::CommandKind::kGoto, reason);
          break;
        }
        commands.go_to = true;
        commands.target_m = c.target_m;
        break;
      case dds::CommandKind::kHome:
        home_requested_ = true;  // answered by update_homing()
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
        // The operator's acknowledgement; at rest it also re-arms a drive
        // that tripped or was stopped (never by itself): decide().
        commands.reset = true;
        break;
      case dds::CommandKind::kResetStopMargins:
        // Not the supervisor's: the loop answers it (reset_stop_margins()).
        margins_reset_requested_ = true;
        for (std::size_t i = 0; i < sizeof margins_reset_by_; ++i)
          margins_reset_by_[i] = c.sender[i];
        margins_reset_by_[sizeof margins_reset_by_ - 1] = '\0';
        break;
    }
  }
  if (stop_for_homing_) {
    // The reference was lost: a motion on it stops (anti-swing braking).
    stop_for_homing_ = false;
    if (moving(last_mode_) || last_mode_ == Mode::kHolding) commands.stop = true;
  }
  if (shutdown_requested() && !stop_issued_) {
    stop_issued_ = true;
    shutdown_started_ns_ = now_ns;
    if (tap_ != nullptr) tap_->shutdown(now_ns);
    if (moving(last_mode_) || last_mode_ == Mode::kHolding) commands.stop = true;
  }
}

void ControlLoop::report_faults(std::uint32_t flags, TimeNs now_ns, const dds::StateRecord& at) {
  const std::uint32_t raised = flags & ~fault_flags_;
  for (int bit = 0; bit < kFaultFlagCount; ++bit) {
    const std::uint32_t f = 1u << bit;
    if ((raised & f) == 0) continue;
    ++counters_.faults_raised[static_cast<std::size_t>(bit)];
    if (f == kFaultOutsideEnvelope) {
      // Which bound, and the value beyond it.
      char reason[dds::kReasonMaxLength + 1] = {};
      double value = 0.0;
      envelope_text(reason, value);
      push_event(dds::make_event(dds::EventKind::kFault, static_cast<std::uint64_t>(now_ns),
                                 at.mode, at.mode, at, value, reason));
      continue;
    }
    push_event(dds::make_event(dds::EventKind::kFault, static_cast<std::uint64_t>(now_ns), at.mode,
                               at.mode, at, 0.0, fault_flag_text(f)));
  }
  if (fault_flags_ != 0 && flags == 0) {
    push_event(dds::make_event(dds::EventKind::kFaultInputsClear,
                               static_cast<std::uint64_t>(now_ns), at.mode, at.mode, at, 0.0,
                               "fault inputs cleared"));
  }
  fault_flags_ = flags;
}

void ControlLoop::envelope_text(char (&reason)[dds::kReasonMaxLength + 1], double& value) const {
  rt::append_text(reason, fault_flag_text(kFaultOutsideEnvelope));
  const State& s = envelope_state_;
  const safety::SafetyCycle& cycle = *system_.safety;
  const bool state_model = cycle.uses_state_model() && cycle.model().state.has_value();
  const safety::StateEnvelope box =
      state_model ? cycle.model().state->envelope()
                  : safety::StateEnvelope{cycle.model().velocity.v_max_mps(), 0.0, 0.0};
  const double scale = std::sqrt(config_.crane.rope_length_m / config_.crane.gravity_mps2);
  const char* name = "";
  double bound = 0.0;
  int decimals = 3;
  if ((envelope_exit_ & safety::kNotFinite) != 0) {
    rt::append_text(reason, ": a state value is not finite");
    value = 0.0;
    return;
  }
  if ((envelope_exit_ & safety::kSpeedOutside) != 0) {
    name = ": |v| = ";
    value = std::abs(s(kV));
    bound = box.v_mps;
  } else if ((envelope_exit_ & safety::kSwingAngleOutside) != 0) {
    name = ": |theta| = ";
    value = std::abs(s(kTheta));
    bound = box.theta_rad;
    decimals = 4;
  } else {
    name = ": |sqrt(l/g) theta_dot| = ";
    value = scale * std::abs(s(kThetaDot));
    bound = box.omega_rad;
    decimals = 4;
  }
  const bool speed = (envelope_exit_ & safety::kSpeedOutside) != 0;
  rt::append_text(reason, name);
  append_fixed(reason, value, decimals);
  rt::append_text(reason, speed ? " m/s > " : " rad > ");
  append_fixed(reason, bound, decimals);
  rt::append_text(reason, speed ? " m/s" : " rad");
}

bool ControlLoop::push_stop_item(const StopItem& item) {
  if (stop_channels_.items.try_push(item)) return true;
  ++counters_.stops_dropped;
  stop_channels_.items_dropped.fetch_add(1, std::memory_order_relaxed);
  return false;
}

// RESET_STOP_MARGINS: the predictor's region margins back to the learned
// model, only at rest (a valid estimate, not MOVING or BRAKING: no braking
// decision may rest on a margin that changes under it) and only when the
// monitor's queue takes the reset, so that it is logged (who, when) before
// it acts. Refused otherwise, with the reason; answered like every command.
void ControlLoop::reset_stop_margins(const Decision& d, TimeNs now_ns) {
  if (!margins_reset_requested_) return;
  margins_reset_requested_ = false;
  constexpr auto kind = dds::CommandKind::kResetStopMargins;
  safety::StatePredictor* predictor = system_.safety->state_predictor();
  char reason[dds::kReasonMaxLength + 1] = {};
  rt::append_text(reason, "RESET_STOP_MARGINS refused: ");
  if (predictor == nullptr || !system_.safety->uses_state_model()) {
    rt::append_text(reason, "the velocity model has no region margins");
    cycle_commands_.refuse(kind, reason);
    return;
  }
  if (!d.at_rest || moving(d.out.mode)) {
    rt::append_text(reason, "not at rest (mode ");
    rt::append_text(reason, safety::to_string(d.out.mode));
    if (d.estimate_ok) {
      rt::append_text(reason, ", v = ");
      append_fixed(reason, estimator_.state()(kV), 3);
      rt::append_text(reason, " m/s");
    } else {
      rt::append_text(reason, ", estimate invalid");
    }
    rt::append_text(reason, ")");
    cycle_commands_.refuse(kind, reason);
    return;
  }
  StopItem item;
  item.kind = StopItem::Kind::kReset;
  for (std::size_t i = 0; i < sizeof item.by; ++i) item.by[i] = margins_reset_by_[i];
  item.by[sizeof item.by - 1] = '\0';
  item.stamp_ns = static_cast<std::uint64_t>(now_ns);
  item.mode = to_dds_mode(d.out.mode);
  if (!push_stop_item(item)) {
    rt::append_text(reason,
                    "the stop monitor's queue is full (the reset could not be logged); "
                    "send it again");
    cycle_commands_.refuse(kind, reason);
    return;
  }
  predictor->reset_region_margins();
  ++margin_reset_generation_;
  ++counters_.stop_margins_resets;
}

void ControlLoop::apply_stop_margins() {
  safety::StatePredictor* predictor = system_.safety->state_predictor();
  MarginUpdate u;
  while (stop_channels_.margins.try_pop(u)) {
    if (tap_ != nullptr) tap_->margin(cycle_now_ns_, u);
    // Judged before the last reset: that reset removed it.
    if (u.reset_generation < margin_reset_generation_) continue;
    if (predictor == nullptr) continue;
    const bool reach = predictor->widen_region(u.region, u.margin_m);
    const bool time = predictor->widen_region_stop_time(u.region, u.stop_time_margin_s);
    if (reach || time) ++counters_.stop_margins_applied;
  }
}

// The stop-performance monitor's part of the cycle: follow a real braking
// from its decision to rest and hand the record to the monitor's thread.
// A braking is followed only with the state model. It starts at the braking
// decision (braking_started) of a valid estimate that is not at rest; the
// prediction is the state predictor's on the state the safety cycle got,
// in the frame of the side the cycle watched (CycleOutput::obstacle_side).
// Each cycle the payload's advance x + l sin(theta) of the loop's own
// estimate (in that frame, from its value at the decision) raises the
// observed reach; at rest the remaining free swing counts too (the payload
// of a held trolley swings out to x + l sin(amplitude)), and the record is
// queued. A braking that ends otherwise is abandoned and counted, never
// judged: the drive's own quick stop (not the braking controller's stop),
// an invalid estimate, a new motion or the drive disabled; so is one decided
// outside the envelope (no bound was predicted). An ESTOP or a
// FAULT during the braking keeps it followed while the braking controller
// drives the trolley (those modes brake with it).
void ControlLoop::monitor_stop(const Decision& d, TimeNs now_ns) {
  StopTrack& k = stop_track_;
  safety::StatePredictor* predictor = system_.safety->state_predictor();
  if (predictor == nullptr || !system_.safety->uses_state_model()) return;
  const double l = config_.crane.rope_length_m;
  if (!k.active && d.out.braking_started && d.estimate_ok && !d.at_rest) {
    const double ds = safety::side_sign(d.out.obstacle_side);
    const State& s = d.state;
    const safety::StatePrediction p =
        predictor->predict(ds * s(kV), ds * s(kTheta), ds * s(kThetaDot));
    if (!p.in_envelope) {
      // Its prediction was no bound (the envelope fault brakes it): judging
      // it would widen a region for a promise never made.
      ++counters_.stops_abandoned;
      return;
    }
    k = StopTrack{};
    k.active = true;
    k.side_sign = ds;
    k.start_m = ds * (s(kX) + l * std::sin(s(kTheta)));
    k.record.decision_t_s = drivers::to_seconds(d.t_act - epoch_ns_);
    k.record.v_mps = ds * s(kV);
    k.record.theta_rad = ds * s(kTheta);
    k.record.theta_dot_radps = ds * s(kThetaDot);
    k.record.predicted_reach_m = p.reach_m;
    k.record.predicted_stop_time_s = p.stop_time_s;
    k.record.region = p.region;
  }
  if (!k.active) return;
  if (!d.estimate_ok || quick_stopped_ || drive_disabled_ || d.out.mode == Mode::kMoving ||
      d.out.actuation == safety::Actuation::kNominal) {
    k.active = false;
    ++counters_.stops_abandoned;
    return;
  }
  const State& e = estimator_.state();
  const double ds = k.side_sign;
  k.max_m = std::max(k.max_m, ds * (e(kX) + l * std::sin(e(kTheta))) - k.start_m);
  if (!d.at_rest) return;
  const double amplitude = std::sqrt(e(kTheta) * e(kTheta) +
                                     l / config_.crane.gravity_mps2 * e(kThetaDot) * e(kThetaDot));
  k.max_m = std::max(k.max_m, ds * e(kX) + l * std::sin(amplitude) - k.start_m);
  k.record.observed_reach_m = k.max_m;
  k.record.stop_time_s = drivers::to_seconds(now_ns - epoch_ns_) - k.record.decision_t_s;
  StopItem item;
  item.kind = StopItem::Kind::kStop;
  item.record = k.record;
  item.stamp_ns = static_cast<std::uint64_t>(now_ns);
  item.mode = to_dds_mode(d.out.mode);
  if (push_stop_item(item)) ++counters_.stops_recorded;
  k.active = false;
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
      case safety::EventType::kCoverageLost:
        push_event(dds::make_event(dds::EventKind::kBrakeDecision, stamp, s.mode, s.mode, s, 0.0,
                                   "no usable scanner covers the direction of travel"));
        break;
      case safety::EventType::kArrived:
        push_event(dds::make_event(dds::EventKind::kInfo, stamp, s.mode, s.mode, s, rec.target_m,
                                   "arrived at the target"));
        break;
      case safety::EventType::kCommandRejected: {
        // The supervisor's refusal becomes this command's verdict (below).
        const dds::CommandKind kind = to_dds_command(e.command);
        char reason[dds::kReasonMaxLength + 1] = {};
        refusal_text(reason, e, rec);
        if (rearmed_this_cycle_ && e.command == safety::Command::kReset) {
          rt::append_text(reason,
                          "; the drive is re-armed: the braking controller brings the "
                          "crane to rest, RESET again then");
        }
        cycle_commands_.refuse(kind, reason);
        break;
      }
    }
  }
  cycle_commands_.finish(stamp, to_dds_mode(mode_before_commands_), s.mode, s,
                         [this](const dds::EventRecord& v) { push_event(v); });
  cycle_commands_.clear();
  if (tap_ != nullptr) tap_->cycle(now_ns, rec);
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
  // The homed frame: the travel limits, targets and the world are in it.
  in.drive.position_m += config_.homing.position_offset_m;
  for (std::size_t i = 0; i < scanners_.size(); ++i) {
    ScannerState& k = scanners_[i];
    const std::uint32_t last_scan_sequence = k.scan.header.sequence;
    const bool had_scan = k.have_scan;
    if (system_.range_scanners[i]->read(now_ns, k.scan)) k.have_scan = true;
    k.new_scan = k.have_scan && (!had_scan || k.scan.header.sequence != last_scan_sequence);
    have_scan_ = have_scan_ || k.have_scan;
  }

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
  const bool drive_plausible =
      std::isfinite(drive.position_m) && std::isfinite(drive.velocity_mps) &&
      std::abs(drive.velocity_mps) <= pl.max_speed_mps &&
      // Before homing the position is relative: no travel check.
      (homing_ != HomingState::kHomed || (drive.position_m >= x_low && drive.position_m <= x_high));
  const SampleStatus drive_status =
      drive_monitor_.check(true, drive.header, now_ns, drive_plausible);
  in.drive_fresh = drive_status == SampleStatus::kFresh;
  in.drive_implausible =
      drive_status == SampleStatus::kInvalid && drive.header.valid && !drive_plausible;
  in.drive_state_ok = drive.state == DriveState::kEnabled || drive.state == DriveState::kEnabling;

  // The rope length (hoist.sensor): judged like the swing (RopeLengthMonitor).
  if (system_.rope_length_sensor) {
    in.rope = system_.rope_length_sensor->read(now_ns);
    const RopeLengthMonitor::Verdict v = rope_monitor_.check(in.rope, now_ns);
    in.rope_fresh = v.fresh;
    in.rope_implausible = v.implausible;
    in.rope_outside_model = v.outside_model;
  }
  return in;
}

// 2. Estimate the state at the cycle's time (StateEstimator).
void ControlLoop::estimate(const Inputs& in, TimeNs now_ns) {
  estimator_.update(now_ns, in.swing, in.swing_fresh, in.drive, in.drive_fresh);
}

// 3. The obstacle from the newest scan (detected once per new scan).
void ControlLoop::perceive(const Inputs& /*in*/, TimeNs now_ns) {
  // Every scanner's new scan, both corridors: which side can brake the crane
  // is the safety cycle's choice, from the commanded motion (never from the
  // sign of a noisy speed; craned/safety/safety_cycle.hpp).
  const State& state = estimator_.state();
  for (std::size_t i = 0; i < scanners_.size(); ++i) {
    ScannerState& k = scanners_[i];
    perception::ObstacleDetector& detector = *system_.detectors[i];
    if (k.have_scan && k.new_scan) {
      k.degraded = false;
      for (int side = 0; side < safety::kSides; ++side) {
        const auto j = static_cast<std::size_t>(side);
        const int direction = side == 0 ? 1 : -1;
        const perception::ObstacleDetection m = detector.detect(k.scan, state(kTheta), direction);
        // Blind where it looks (its field of view reaches that corridor): unusable.
        if (m.degraded && detector.coverage_mask(k.scan, direction) != 0) k.degraded = true;
        k.coverage[j] = m.coverage_mask;
        safety::ObstacleMeasurement& o = k.obstacles[j];
        o.present = m.present;
        o.distance_m = m.distance_m;
        o.stamp_s = drivers::to_seconds(m.stamp_ns - epoch_ns_);
        // Where the trolley was when the scan was taken (not extrapolated
        // back at today's speed: that is wrong while it brakes).
        o.trolley_x_m = estimator_.trolley_x_at(m.stamp_ns);
      }
    }
    k.monitor.check(k.have_scan, k.scan.header, now_ns, !k.have_scan || !k.degraded);
  }
}

std::uint32_t ControlLoop::fault_input(const Inputs& in) const {
  std::uint32_t flags = 0;
  if (swing_monitor_.tripped()) flags |= kFaultSwingStale;
  if (in.swing_implausible) flags |= kFaultSwingImplausible;
  if (all_scanners_tripped()) flags |= kFaultScannerStale;
  if (drive_monitor_.tripped()) flags |= kFaultDriveStale;
  if (in.drive_implausible) flags |= kFaultDriveImplausible;
  if (system_.rope_length_sensor) {
    if (rope_monitor_.tripped()) flags |= kFaultRopeStale;
    if (in.rope_implausible) flags |= kFaultRopeImplausible;
    if (in.rope_outside_model) flags |= kFaultRopeOutsideModel;
  }
  // The drive off on purpose (shutdown, ESTOP at rest, the shutdown's own
  // quick stop when time ran out) is no fault.
  const bool stopped_on_purpose =
      drive_disabled_ || estop_disabled_ || (shutdown_requested() && shutdown_quick_stop_ns_ >= 0);
  if (!in.drive_state_ok && !stopped_on_purpose) flags |= kFaultDriveState;
  if (in.drive.fault_code == kDriveCodeCommandTimeout) flags |= kFaultDriveCommandTimeout;
  if (in.drive.fault_code == kDriveCodeHeartbeat) flags |= kFaultDriveHeartbeat;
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
  d.t_act =
      estimator_.compensator().enabled() ? estimator_.compensator().acting_time(d.t_solve) : now_ns;
  in.t_s = drivers::to_seconds(d.t_act - epoch_ns_);
  // Never a controller on an invalid state: the safety cycle gets the last
  // valid one (its supervisor must still step, latch and answer), and
  // act() does not use its force.
  const State state = estimator_.state_at(d.t_act);
  d.estimate_ok = estimator_.valid() && state.allFinite();
  if (d.estimate_ok) {
    last_valid_state_ = state;
    estimate_seen_valid_ = true;
  } else if (estimate_seen_valid_ || counters_.cycles >= estimate_grace_cycles_) {
    d.fault_flags |= kFaultEstimateInvalid;
  }
  in.state = d.estimate_ok ? state : last_valid_state_;
  d.state = in.state;
  // Outside the learned envelope the predictor's reach is no bound (it is
  // the value at the nearest state of the box): a fault input, in this very
  // cycle, wherever a braking decision may still rest on it (IDLE, MOVING,
  // HOLDING). Not once the braking controller already brings the crane to
  // rest (BRAKING, FAULT, ESTOP): that braking's reach was bounded at its
  // decision, and its own run leaves the box on the way (the swing rate
  // peaks while it brakes; the learning ran it from inside to rest). Not a
  // quick stop: the estimate is valid and the drive controllable, so the
  // supervisor latches FAULT and the braking controller brings the crane to
  // rest (stop category 1), the shortest payload stop there is
  // (docs/safety.md, "Outside the envelope"). The state model only: the
  // velocity model (the paper's method, safe_distance.model: velocity) is
  // no bound anywhere (docs/safe-distance.md), its |v| <= v_max flag
  // (speed noise at cruise crosses it) stays in the record.
  const Mode mode_now = system_.safety->mode();
  const bool braking_now =
      mode_now == Mode::kBraking || mode_now == Mode::kFault || mode_now == Mode::kEstop;
  envelope_exit_ = d.estimate_ok && !braking_now && system_.safety->uses_state_model()
                       ? system_.safety->envelope_exit(state)
                       : 0;
  if (envelope_exit_ != 0) {
    d.fault_flags |= kFaultOutsideEnvelope;
    envelope_state_ = state;
  }
  apply_stop_margins();
  d.at_rest = d.estimate_ok && config_.safety.rest.at_rest(config_.crane, estimator_.state());
  // Fused in crane coordinates, each scan with its own stamp and the
  // trolley's x at it: per side the nearest obstacle in the world frame
  // among the scanners that are not tripped (of the same object, the newest
  // scan; safety::fuse_measurements), and the OR of their coverage.
  for (int side = 0; side < safety::kSides; ++side) {
    const auto j = static_cast<std::size_t>(side);
    std::uint64_t mask = 0;
    std::size_t n = 0;
    for (const ScannerState& k : scanners_) {
      if (!k.have_scan || k.monitor.tripped()) continue;
      mask |= k.coverage[j];
      fuse_buffer_[n++] = k.obstacles[j];
    }
    in.obstacles[j] = safety::fuse_measurements(fuse_buffer_.data(), n, safety::side_sign(side),
                                                config_.perception.fusion_tolerance_m);
    in.covered[j] = perception::ObstacleDetector::covered(mask);
  }
  take_commands(in.commands, now_ns);
  last_commands_ = in.commands;

  // A RESET at rest with nothing wrong but the drive's own state (tripped,
  // stopped by itself, quick-stopped or disabled by the loop) re-arms the
  // drive now, so that one RESET clears it; the drive's causes are not
  // handed to the supervisor this cycle (a drive that does not come back
  // raises them again in the next one).
  // The trolley must be still (the drive's own ramp over); a payload still
  // swinging under a held trolley is damped by the braking controller once
  // the drive is re-armed (FAULT stays until a RESET at rest).
  std::uint32_t supervisor_faults = d.fault_flags;
  const bool trolley_still =
      d.estimate_ok &&
      std::abs(estimator_.state()(kV)) <= kRearmSpeedFactor * config_.safety.rest.velocity_mps;
  if (in.commands.reset && !shutdown_requested() && trolley_still &&
      (d.fault_flags & ~kFaultsDriveOwn) == 0 &&
      (quick_stopped_ || estop_disabled_ || (d.fault_flags & kFaultsDriveOwn) != 0)) {
    d.rearm = true;
    supervisor_faults = 0;
  }
  rearmed_this_cycle_ = d.rearm;
  in.fault = supervisor_faults != 0;

  d.solve_start_wall_ns = monotonic_now_ns();
  d.out = system_.safety->step(in);
  rec.solve_us = ns_to_us(monotonic_now_ns() - d.solve_start_wall_ns);
  // The controller's verdict acts in this very cycle (act() quick-stops);
  // the supervisor latches it from the next.
  if (d.out.actuation != safety::Actuation::kNone && !d.out.controller_ok) {
    ++controller_failures_;
  } else {
    controller_failures_ = 0;
  }
  if (controller_failures_ >= config_.loop.controller_fault_cycles)
    d.fault_flags |= kFaultController;
  last_mode_ = d.out.mode;
  have_target_ = d.out.has_target && moving(d.out.mode);
  target_m_ = d.out.target_m;
  return d;
}

void ControlLoop::homing_event(dds::EventKind kind, TimeNs now_ns, double value,
                               const char* reason) {
  dds::StateRecord at;
  at.mode = to_dds_mode(last_mode_);
  at.x_m = estimator_.sampled_x_m();
  at.v_mps = estimator_.sampled_v_mps();
  at.homing = static_cast<std::uint32_t>(homing_);
  push_event(dds::make_event(kind, static_cast<std::uint64_t>(now_ns), at.mode, at.mode, at, value,
                             reason));
}

// Homing (homing.method: drive). HOME starts the drive's procedure in IDLE
// at rest with the drive enabled and no fault input; the drive moves by
// itself until it reports attained (-> homed) or an error (-> failed, the
// drive stopped itself and latched a fault). A STOP, ESTOP, fault input or
// homing.timeout_s (+ 1 s: the drive's own timeout comes first) during it
// quick-stops the drive (-> failed). A homed drive that reports its
// reference gone (a reboot, re-activation) is unhomed again; a motion then
// running is stopped.
void ControlLoop::update_homing(const Inputs& in, const Decision& d,
                                const safety::Commands& commands, TimeNs now_ns) {
  const bool requested = home_requested_;
  home_requested_ = false;
  constexpr auto kHome = dds::CommandKind::kHome;
  if (!config_.homing.required()) {
    if (requested) {
      char reason[dds::kReasonMaxLength + 1] = {};
      rt::append_text(reason, "HOME refused: homing.method is ");
      rt::append_text(reason, to_string(config_.homing.method));
      rt::append_text(reason, ": the position is absolute, there is nothing to home");
      cycle_commands_.refuse(kHome, reason);
    }
    return;
  }
  const drivers::DriveHoming drive = in.drive.homing;
  switch (homing_) {
    case HomingState::kHoming: {
      const bool abort = commands.stop || commands.estop || d.fault_flags != 0;
      const bool timed_out = now_ns > homing_deadline_ns_;
      if (drive == drivers::DriveHoming::kAttained) {
        homing_ = HomingState::kHomed;
        system_.safety->hold_where_it_is();  // a target of the old frame is no target now
        homing_event(dds::EventKind::kInfo, now_ns, in.drive.position_m,
                     "homed: the trolley's position is referenced (value = x, m)");
      } else if (drive == drivers::DriveHoming::kError) {
        homing_ = HomingState::kFailed;
        homing_event(dds::EventKind::kFault, now_ns, static_cast<double>(in.drive.fault_code),
                     "homing failed: the drive reports a homing error (value = its fault code); "
                     "RESET, then HOME again");
      } else if (abort || timed_out) {
        if (!quick_stopped_) {
          system_.trolley_drive->quick_stop(now_ns);
          quick_stopped_ = true;
          ++counters_.drive_quick_stops;
        }
        homing_ = HomingState::kFailed;
        homing_event(dds::EventKind::kFault, now_ns, 0.0,
                     timed_out ? "homing failed: not finished within homing.timeout_s; the drive "
                                 "is quick-stopped"
                               : "homing aborted (STOP, ESTOP or a fault input); the drive is "
                                 "quick-stopped");
      }
      break;
    }
    case HomingState::kHomed:
      if (drive != drivers::DriveHoming::kAttained) {
        homing_ = HomingState::kUnhomed;
        stop_for_homing_ = true;  // a motion now running stops (next cycle's STOP)
        homing_event(dds::EventKind::kFault, now_ns, 0.0,
                     "homing lost: the drive's position is no longer referenced; HOME again");
      }
      break;
    default:
      break;
  }
  if (!requested) return;
  char reason[dds::kReasonMaxLength + 1] = {};
  rt::append_text(reason, "HOME refused: ");
  const DriveState ds = in.drive.state;
  if (homing_ == HomingState::kHoming) {
    rt::append_text(reason, "the homing is already running");
  } else if (d.out.mode != Mode::kIdle) {
    rt::append_text(reason, "does not apply in mode ");
    rt::append_text(reason, safety::to_string(d.out.mode));
    rt::append_text(reason, " (IDLE only: RESET first)");
  } else if (!d.at_rest) {
    rt::append_text(reason, "not at rest");
  } else if (d.fault_flags != 0 || quick_stopped_ || estop_disabled_ ||
             ds != DriveState::kEnabled) {
    rt::append_text(reason, "the drive is not enabled or a fault input is set (RESET first)");
  } else if (!system_.trolley_drive->start_homing(now_ns)) {
    rt::append_text(reason, "the drive could not start its homing procedure");
  } else {
    homing_ = HomingState::kHoming;
    homing_deadline_ns_ = now_ns + drivers::from_seconds(config_.homing.drive.timeout_s + 1.0);
    homing_event(dds::EventKind::kInfo, now_ns, 0.0, "homing started");
    return;
  }
  cycle_commands_.refuse(kHome, reason);
}

// 5. The drive. When the state or the drive cannot be trusted it stops on
// its own quick-stop ramp (latched until a RESET re-arms it); in ESTOP it is
// disabled once at rest. Then the shutdown sequence. Returns false once the
// drive is disabled for good.
bool ControlLoop::act(const Inputs& in, const Decision& d, TimeNs now_ns, CycleRecord& rec) {
  const drivers::DriveFeedback& drive = in.drive;
  const bool quick = (d.fault_flags & kFaultsQuickStop) != 0 || drive.state == DriveState::kFault ||
                     drive.state == DriveState::kQuickStop;
  double commanded = 0.0;
  bool commanding = false;
  if (!drive_disabled_) {
    if (d.rearm) {
      // Out of a held quick stop first (the drive ignores enable() in it).
      if (drive.state == DriveState::kQuickStop) system_.trolley_drive->disable(now_ns);
      system_.trolley_drive->fault_reset(now_ns);
      system_.trolley_drive->enable(now_ns);
      quick_stopped_ = false;
      estop_disabled_ = false;
    } else if (quick && !quick_stopped_) {
      system_.trolley_drive->quick_stop(now_ns);
      quick_stopped_ = true;
      ++counters_.drive_quick_stops;
    }
    if (!d.rearm && d.out.mode == Mode::kEstop && d.at_rest && !estop_disabled_) {
      // Stop category 1: the power off once the crane is at rest.
      system_.trolley_drive->disable(now_ns);
      estop_disabled_ = true;
    } else if (!d.rearm && !quick_stopped_ && !estop_disabled_ && in.drive_state_ok) {
      // The command of a valid estimate only (0 in the start-up cycles
      // before the first one: the drive's command timeout stays fed; with a
      // speed-controlled drive 0 m/s, its ramp to standstill). It is of the
      // crane's drive kind (crane.drive.mode): a force (CiA 402 CST) or the
      // speed setpoint of the drive's speed loop (CSV).
      commanded = d.estimate_ok ? d.out.force_n : 0.0;
      if (d.out.command_kind == CommandKind::kVelocity) {
        system_.trolley_drive->command_velocity(now_ns, commanded);
      } else {
        system_.trolley_drive->command_force(now_ns, commanded);
      }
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
  // quick-stopping by itself and has finished). Out of time: the drive's
  // quick stop, then disabled at rest or kQuickStopAllowanceS later.
  rec.at_rest = d.at_rest;  // of a valid estimate only: a stale one never proves rest
  if (!shutdown_requested() || drive_disabled_) return true;
  const bool braked = rec.at_rest && !moving(d.out.mode);
  const bool ramp_done =
      quick_stopped_ &&
      (drive.state == DriveState::kDisabled || drive.state == DriveState::kFault ||
       drive_monitor_.tripped() || (d.at_rest && drive.state == DriveState::kQuickStop));
  const bool timed_out = now_ns - shutdown_started_ns_ >= shutdown_timeout_ns_;
  if (timed_out && !quick_stopped_ && !braked) {
    system_.trolley_drive->quick_stop(now_ns);
    quick_stopped_ = true;
    ++counters_.drive_quick_stops;
    shutdown_quick_stop_ns_ = now_ns;
    return true;
  }
  // A quick stop still ramping from before the time was up gets the same allowance.
  if (timed_out && quick_stopped_ && shutdown_quick_stop_ns_ < 0) shutdown_quick_stop_ns_ = now_ns;
  const bool allowance_over =
      timed_out && now_ns - shutdown_quick_stop_ns_ >= drivers::from_seconds(kQuickStopAllowanceS);
  if (braked || ramp_done || allowance_over || estop_disabled_) {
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
  rec.obstacle_side = static_cast<std::uint32_t>(out.obstacle_side);
  const safety::CycleOutput::Side& plus = out.sides[0];
  const safety::CycleOutput::Side& minus = out.sides[1];
  rec.plus_x_covered = plus.covered;
  rec.plus_x_obstacle_present = plus.present;
  rec.plus_x_obstacle_distance_m = plus.distance_m;
  rec.plus_x_obstacle_velocity_mps = plus.velocity_mps;
  rec.minus_x_covered = minus.covered;
  rec.minus_x_obstacle_present = minus.present;
  rec.minus_x_obstacle_distance_m = minus.distance_m;
  rec.minus_x_obstacle_velocity_mps = minus.velocity_mps;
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
  rec.homing = static_cast<std::uint32_t>(homing_);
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
  cycle_now_ns_ = now_ns;
  CycleRecord rec;
  rec.cycle = counters_.cycles;
  rec.t_s = drivers::to_seconds(now_ns - epoch_ns_);

  const Inputs in = read_inputs(now_ns);
  estimate(in, now_ns);
  perceive(in, now_ns);
  const Decision d = decide(in, now_ns, rec);
  update_homing(in, d, last_commands_, now_ns);
  const bool keep_running = act(in, d, now_ns, rec);
  monitor_stop(d, now_ns);
  reset_stop_margins(d, now_ns);
  fill_record(in, d, now_ns, rec);

  counters_.swing_stale = swing_monitor_.stale_total();
  counters_.scanner_stale = 0;
  counters_.scanner_lost = 0;
  for (const ScannerState& k : scanners_) {
    counters_.scanner_stale += k.monitor.stale_total();
    counters_.scanner_lost += k.monitor.lost_total();
  }
  counters_.drive_stale = drive_monitor_.stale_total();
  counters_.swing_lost = swing_monitor_.lost_total();
  counters_.drive_lost = drive_monitor_.lost_total();
  counters_.estimator_reinitialisations = estimator_.reinitialisations();
  counters_.carries_cut = estimator_.compensator().horizon_limited();
  counters_.supervisor_events_dropped += static_cast<std::uint64_t>(d.out.events.dropped);
  if (d.out.braking_started) {
    const auto reason = static_cast<std::size_t>(d.out.reason);
    if (reason < counters_.brake_decisions.size()) ++counters_.brake_decisions[reason];
  }
  const TimeNs exec_ns = monotonic_now_ns() - wake_ns;
  rec.latency_us = ns_to_us(latency_ns);
  rec.exec_us = ns_to_us(exec_ns);
  latency_.add(latency_ns);
  exec_.add(exec_ns);
  publish(rec, d.out, now_ns);

  ++counters_.cycles;
  cycle_count_.store(counters_.cycles, std::memory_order_relaxed);
  if (metrics_ != nullptr) {  // never waits, not even with backpressure
    MetricsRecord m;
    m.latency_us = rec.latency_us;
    m.exec_us = rec.exec_us;
    m.mode = rec.mode;
    m.fault_flags = rec.fault_flags;
    m.homing = rec.homing;
    m.counters = counters_;
    if (!metrics_->try_push(m)) ++counters_.metrics_dropped;
  }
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
