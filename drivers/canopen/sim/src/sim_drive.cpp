#include "craned/drivers/canopen/sim/sim_drive.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "craned/drivers/canopen/emcy.hpp"
#include "craned/drivers/canopen/error_frame.hpp"
#include "craned/drivers/canopen/sdo.hpp"

namespace craned::drivers::canopen::sim {

const char* to_string(DriveFault f) {
  switch (f) {
    case DriveFault::kNone:
      return "none";
    case DriveFault::kEmcy:
      return "emcy";
    case DriveFault::kFaultState:
      return "fault-state";
    case DriveFault::kLostHeartbeat:
      return "lost-heartbeat";
    case DriveFault::kSilence:
      return "silence";
    case DriveFault::kBusOff:
      return "bus-off";
    case DriveFault::kHomingError:
      return "homing-error";
  }
  return "?";
}

std::optional<DriveFault> parse_drive_fault(const std::string& s) {
  for (DriveFault f : {DriveFault::kEmcy, DriveFault::kFaultState, DriveFault::kLostHeartbeat,
                       DriveFault::kSilence, DriveFault::kBusOff, DriveFault::kHomingError}) {
    if (s == to_string(f)) return f;
  }
  return std::nullopt;
}

SimCia402Drive::SimCia402Drive(CanBus& bus, const SimDriveConfig& config)
    : SimNode(bus, config.node), cfg_(config), zero_m_(config.position_zero_m) {
  od_.set(0x1000, 0, 0x00020192);  // CiA 402 servo drive
  od_.add(kObjControlword, 0, 0, 2, Access::kReadWrite, true);
  od_.add(kObjStatusword, 0, statusword_for(state_), 2, Access::kRead, true);
  od_.add(kObjQuickStopOption, 0, 2, 2);
  od_.add(kObjAbortConnection, 0, 1, 2);  // CiA 402's default: fault
  od_.add(kObjQuickStopDecel, 0, cfg_.scaling.decel_counts_per_s2(cfg_.quick_stop_decel_mps2), 4);
  od_.add(kObjModeOfOperation, 0, 0, 1, Access::kReadWrite, true);
  od_.add(kObjModeDisplay, 0, 0, 1, Access::kRead, true);
  od_.add(kObjPositionActual, 0, 0, 4, Access::kRead, true);
  od_.add(kObjVelocityActual, 0, 0, 4, Access::kRead, true);
  od_.add(kObjTargetTorque, 0, 0, 2, Access::kReadWrite, true);
  od_.add(0x6076, 0, 1000, 4, Access::kRead);  // rated torque, mNm (informative)
  od_.add(kObjTorqueActual, 0, 0, 2, Access::kRead, true);
  od_.add(kObjTargetVelocity, 0, 0, 4, Access::kReadWrite, true);
  od_.add(kObjHomingMethod, 0, 0, 1);
  od_.add(kObjHomingSpeeds, 0, 2, 1, Access::kRead);
  od_.add(kObjHomingSpeeds, 1, 0, 4);
  od_.add(kObjHomingSpeeds, 2, 0, 4);
  od_.add(kObjHomingAccel, 0, 0, 4);
  od_.add(kObjHomeOffset, 0, 0, 4);
  od_.add(0x6502, 0, (1U << (kModeCsv - 1)) | (1U << (kModeCst - 1)) | (1U << (kModeHoming - 1)), 4,
          Access::kRead);
  // Factory PDO layout differs from the one the master configures, on purpose:
  // the master must map what it uses.
  add_rpdo(1, {0x60400010});
  add_tpdo(1, {0x60410010}, 255, 0);
  add_tpdo(2, {0x60640020}, 255, 0);
}

std::uint32_t SimCia402Drive::check_od_write(std::uint16_t index, std::uint8_t sub,
                                             std::uint32_t value) {
  (void)sub;
  if (index == kObjModeOfOperation) {
    const auto m = static_cast<std::int8_t>(value);
    if (m != kModeCsv && m != kModeCst && m != kModeHoming) return kSdoAbortBadValue;
    if (homing_running_) return kSdoAbortDeviceState;  // not while homing runs
  }
  if (index == kObjQuickStopOption && value > 8) return kSdoAbortBadValue;
  if (index == kObjAbortConnection && value > 3) return kSdoAbortBadValue;
  if (index == kObjQuickStopDecel && value == 0) return kSdoAbortBadValue;
  return 0;
}

void SimCia402Drive::on_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                 TimeNs now) {
  (void)sub;
  if (index == kObjModeOfOperation) {
    od_.set(kObjModeDisplay, 0, value & 0xFF);
    publish_statusword();  // the mode-specific bits
    emit(now, "\"event\":\"mode\",\"mode\":" + std::to_string(static_cast<std::int8_t>(value)));
  }
  if (index == kObjAbortConnection || index == kObjQuickStopDecel ||
      (index == kObjRpdo1Comm && sub == 5) || index == kObjConsumerHeartbeat) {
    char buf[96];
    std::snprintf(buf, sizeof buf,
                  "\"event\":\"config\",\"index\":\"0x%04X\",\"sub\":%u,\"value\":%u", index, sub,
                  value);
    emit(now, buf);
  }
}

double SimCia402Drive::quick_stop_decel_mps2() const {
  return cfg_.scaling.decel_mps2(od_.get(kObjQuickStopDecel, 0));
}

void SimCia402Drive::publish_statusword() {
  // Bit 7 ("warning") while a communication error is latched.
  std::uint32_t sw = statusword_for(state_) | (comm_error_ != 0 ? 0x0080U : 0U);
  if (static_cast<std::int8_t>(od_.get(kObjModeDisplay, 0)) == kModeHoming) {
    if (homing_attained_) sw |= kSwHomingAttained | kSwTargetReached;
    if (homing_error_) sw |= kSwHomingError | kSwTargetReached;
    if (!homing_running_ && !homing_attained_ && !homing_error_) sw |= kSwTargetReached;
  }
  od_.set(kObjStatusword, 0, sw);
}

void SimCia402Drive::homing_step(TimeNs now) {
  if (!homing_running_) return;
  if (state_ != Cia402State::kOperationEnabled ||
      static_cast<std::int8_t>(od_.get(kObjModeDisplay, 0)) != kModeHoming) {
    homing_running_ = false;  // interrupted (quick stop, disable, mode change)
    homing_v_ref_mps_ = 0.0;
    publish_statusword();
    object_changed(kObjStatusword, now);
    return;
  }
  const auto method = static_cast<std::int8_t>(od_.get(kObjHomingMethod, 0));
  const double offset_m =
      cfg_.scaling.position_m(static_cast<std::int32_t>(od_.get(kObjHomeOffset, 0)));
  bool finished = false;
  if (homing_error_injected_ || method == 0 ||
      (method != 35 && method != 37 && !cfg_.home_switch_m)) {
    homing_error_ = true;
    homing_error_injected_ = false;
    finished = true;
  } else if (method == 35 || method == 37) {
    zero_m_ = position_m_ - offset_m;
    homing_attained_ = true;
    finished = true;
  } else if (!homing_stopping_) {
    const double to_switch = *cfg_.home_switch_m - position_m_;
    if (homing_v_ref_mps_ != 0.0 && to_switch * homing_v_ref_mps_ <= 0.0) {
      zero_m_ = *cfg_.home_switch_m - offset_m;  // the switch's edge is the reference
      homing_stopping_ = true;
      homing_v_ref_mps_ = 0.0;
    } else {
      const double speed = std::abs(
          cfg_.scaling.velocity_mps(static_cast<std::int32_t>(od_.get(kObjHomingSpeeds, 1))));
      homing_v_ref_mps_ = std::copysign(speed, to_switch);
    }
  } else if (std::abs(velocity_mps_) < 0.005) {
    homing_attained_ = true;
    finished = true;
  }
  if (finished) {
    homing_running_ = false;
    homing_stopping_ = false;
    homing_v_ref_mps_ = 0.0;
    emit(now, std::string("\"event\":\"homing\",\"result\":\"") +
                  (homing_attained_ ? "attained" : "error") + "\"");
    publish_statusword();
    object_changed(kObjStatusword, now);
  }
  update_force();
}

void SimCia402Drive::set_state(Cia402State s, TimeNs now) {
  if (s == state_) return;
  const bool ramping =
      state_ == Cia402State::kQuickStopActive || state_ == Cia402State::kFaultReactionActive;
  if (!ramping && (s == Cia402State::kQuickStopActive || s == Cia402State::kFaultReactionActive)) {
    ramp_v_mps_ = velocity_mps_;  // the ramp starts from the present velocity
  }
  state_ = s;
  publish_statusword();
  emit(now, std::string("\"event\":\"state\",\"state\":\"") + to_string(s) + "\"");
  update_force();
  object_changed(kObjStatusword, now);
}

void SimCia402Drive::enter_fault(std::uint16_t emcy_code, TimeNs now) {
  if (emcy_code != 0) {
    Emcy e;
    e.code = emcy_code;
    e.error_register = kErrorRegisterGeneric;
    send(make_emcy(node_, e));
    emcy_fault_ = true;
    char buf[64];
    std::snprintf(buf, sizeof buf, "\"event\":\"emcy\",\"code\":\"0x%04X\"", emcy_code);
    emit(now, buf);
  }
  set_state(Cia402State::kFault, now);
}

void SimCia402Drive::apply_controlword(std::uint16_t cw, TimeNs now) {
  const bool reset_edge = (cw & 0x80) && !(last_cw_ & 0x80);
  const bool homing_edge = (cw & kCwHomingStart) && !(last_cw_ & kCwHomingStart);
  if (homing_edge && state_ == Cia402State::kOperationEnabled &&
      static_cast<std::int8_t>(od_.get(kObjModeDisplay, 0)) == kModeHoming) {
    homing_running_ = true;
    homing_stopping_ = false;
    homing_attained_ = false;
    homing_error_ = false;
    homing_v_ref_mps_ = 0.0;
    emit(now, "\"event\":\"homing\",\"result\":\"started\"");
    publish_statusword();
    object_changed(kObjStatusword, now);
  }
  last_cw_ = cw;
  using S = Cia402State;
  // A reset edge acknowledges a latched communication error once its cause
  // is gone (this RPDO arrived; the master's heartbeat must be back too).
  if (reset_edge && comm_error_ != 0 && !consumer_lost() && state_ != S::kFaultReactionActive) {
    comm_error_ = 0;
    od_.set(0x1001, 0, 0);
    if (state_ != S::kFault) send(make_emcy(node_, Emcy{}));  // error reset
    emit(now, "\"event\":\"comm-error-reset\"");
    publish_statusword();
    object_changed(kObjStatusword, now);
  }
  if (state_ == S::kFault || state_ == S::kFaultReactionActive) {
    if (reset_edge && state_ == S::kFault && comm_error_ == 0) {
      ++fault_resets_;
      if (emcy_fault_) {
        send(make_emcy(node_, Emcy{}));  // error reset
        emcy_fault_ = false;
      }
      emit(now, "\"event\":\"fault-reset\"");
      set_state(S::kSwitchOnDisabled, now);
    }
    return;
  }
  if (cw & 0x80) return;  // fault reset outside a fault: no transition
  const bool voltage = cw & 0x02;
  const bool qs_inactive = cw & 0x04;
  if (!voltage) {
    if (state_ != S::kNotReadyToSwitchOn) set_state(S::kSwitchOnDisabled, now);
    return;
  }
  if (!qs_inactive) {  // quick stop
    if (state_ == S::kOperationEnabled) {
      set_state(S::kQuickStopActive, now);
    } else if (state_ == S::kReadyToSwitchOn || state_ == S::kSwitchedOn) {
      set_state(S::kSwitchOnDisabled, now);
    }
    return;
  }
  const std::uint16_t c = cw & 0x0F;
  if (c == 0x06 && state_ == S::kSwitchOnDisabled && comm_error_ != 0) {
    return;  // latched communication error: not ready to switch on until acknowledged
  }
  if (c == 0x06) {  // shutdown
    if (state_ == S::kSwitchOnDisabled || state_ == S::kSwitchedOn ||
        state_ == S::kOperationEnabled) {
      set_state(S::kReadyToSwitchOn, now);
    }
  } else if (c == 0x07) {  // switch on / disable operation
    if (state_ == S::kReadyToSwitchOn || state_ == S::kOperationEnabled)
      set_state(S::kSwitchedOn, now);
  } else if (c == 0x0F) {  // enable operation
    if (state_ == S::kSwitchedOn) set_state(S::kOperationEnabled, now);
  }
}

void SimCia402Drive::on_rpdo(int n, TimeNs now) {
  if (n != 1) return;
  apply_controlword(static_cast<std::uint16_t>(od_.get(kObjControlword, 0)), now);
  update_force();
}

void SimCia402Drive::on_nmt_change(NmtState from, NmtState to, TimeNs now) {
  if (from == NmtState::kBootUp) {
    // A (re)boot: the incremental position counts from here, unreferenced.
    zero_m_ = position_m_;
    homing_attained_ = homing_error_ = homing_running_ = false;
  }
  if (to == NmtState::kPreOperational && state_ == Cia402State::kNotReadyToSwitchOn) {
    set_state(Cia402State::kSwitchOnDisabled, now);  // self-test done after boot
  }
  // Losing operational while powered: stop like a communication abort (0x6007 = quick stop).
  if (to != NmtState::kOperational && state_ == Cia402State::kOperationEnabled) {
    set_state(Cia402State::kQuickStopActive, now);
  }
}

void SimCia402Drive::on_consumer_timeout(std::uint8_t producer, TimeNs now) {
  (void)producer;
  communication_abort(kEmcyHeartbeat, now);  // the master died or stalls
}

void SimCia402Drive::on_rpdo_timeout(int n, TimeNs now) {
  if (n == 1) communication_abort(kEmcyRpdoTimeout, now);  // RPDO1 carries the commands
}

void SimCia402Drive::communication_abort(std::uint16_t code, TimeNs now) {
  using S = Cia402State;
  if (comm_error_ == 0) comm_error_ = code;  // the first cause stays
  od_.set(0x1001, 0, kErrorRegisterGeneric | kErrorRegisterCommunication);
  Emcy e;
  e.code = code;
  e.error_register = kErrorRegisterGeneric | kErrorRegisterCommunication;
  send(make_emcy(node_, e));
  const std::uint32_t option = od_.get(kObjAbortConnection, 0);
  char buf[96];
  std::snprintf(buf, sizeof buf, "\"event\":\"emcy\",\"code\":\"0x%04X\",\"abort_option\":%u", code,
                option);
  emit(now, buf);
  const bool powered = state_ == S::kOperationEnabled || state_ == S::kQuickStopActive;
  switch (option) {
    case 1:  // fault: the fault reaction (the quick-stop ramp), then Fault
      if (state_ == S::kFault || state_ == S::kFaultReactionActive) break;
      emcy_fault_ = true;
      set_state(powered ? S::kFaultReactionActive : S::kFault, now);
      break;
    case 2:  // disable voltage
      if (state_ != S::kFault && state_ != S::kFaultReactionActive &&
          state_ != S::kNotReadyToSwitchOn) {
        set_state(S::kSwitchOnDisabled, now);
      }
      break;
    case 3:  // quick stop
      if (state_ == S::kOperationEnabled) {
        set_state(S::kQuickStopActive, now);
      } else if (state_ == S::kReadyToSwitchOn || state_ == S::kSwitchedOn) {
        set_state(S::kSwitchOnDisabled, now);
      }
      break;
    default:  // 0: no action (the error is still latched and signalled)
      break;
  }
  publish_statusword();
  object_changed(kObjStatusword, now);
}

void SimCia402Drive::inject(DriveFault fault, TimeNs now) {
  emit(now, std::string("\"event\":\"inject\",\"fault\":\"") + to_string(fault) + "\"");
  switch (fault) {
    case DriveFault::kNone:
      break;
    case DriveFault::kEmcy:
      enter_fault(kEmcyOvercurrent, now);
      break;
    case DriveFault::kFaultState:
      enter_fault(0, now);
      break;
    case DriveFault::kLostHeartbeat:
      heartbeat_muted = true;
      break;
    case DriveFault::kSilence:
      silent = true;
      break;
    case DriveFault::kHomingError:
      homing_error_injected_ = true;
      break;
    case DriveFault::kBusOff:
      (void)bus_.send(make_error_frame(kErrBusOff));
      silent = true;  // off the bus: neither sends nor receives
      deaf = true;
      break;
  }
}

void SimCia402Drive::clear_comm_faults(TimeNs now) {
  silent = false;
  deaf = false;
  heartbeat_muted = false;
  emit(now, "\"event\":\"clear\"");
}

void SimCia402Drive::set_feedback(double position_m, double velocity_mps, TimeNs now) {
  (void)now;
  velocity_mps_ = velocity_mps;
  position_m_ = position_m;
  od_.set(kObjPositionActual, 0,
          static_cast<std::uint32_t>(cfg_.scaling.position_counts(position_m - zero_m_)));
  od_.set(kObjVelocityActual, 0,
          static_cast<std::uint32_t>(cfg_.scaling.velocity_counts_per_s(velocity_mps)));
  update_force();
}

void SimCia402Drive::update_force() {
  using S = Cia402State;
  double f = 0.0;
  if (state_ == S::kOperationEnabled) {
    const auto mode = static_cast<std::int8_t>(od_.get(kObjModeDisplay, 0));
    if (mode == kModeCst) {
      f = cfg_.scaling.force_n(static_cast<std::int16_t>(od_.get(kObjTargetTorque, 0)));
    } else if (mode == kModeHoming) {
      // The homing run's velocity loop (0 once stopped: holding).
      f = std::clamp(cfg_.velocity_gain_n_per_mps * (homing_v_ref_mps_ - velocity_mps_),
                     -cfg_.max_force_n, cfg_.max_force_n);
    } else if (mode == kModeCsv) {
      const double v_ref =
          cfg_.scaling.velocity_mps(static_cast<std::int32_t>(od_.get(kObjTargetVelocity, 0)));
      f = std::clamp(cfg_.velocity_gain_n_per_mps * (v_ref - velocity_mps_), -cfg_.max_force_n,
                     cfg_.max_force_n);
    }
  } else if (state_ == S::kQuickStopActive || state_ == S::kFaultReactionActive) {
    // The ramp: the velocity loop on the ramp's setpoint, plus its feed-forward.
    const double ff =
        ramp_v_mps_ != 0.0
            ? -std::copysign(cfg_.ramp_feedforward_kg * quick_stop_decel_mps2(), ramp_v_mps_)
            : 0.0;
    f = std::clamp(ff + cfg_.velocity_gain_n_per_mps * (ramp_v_mps_ - velocity_mps_),
                   -cfg_.max_force_n, cfg_.max_force_n);
  } else {
    // Power stage off: the holding brake.
    f = std::clamp(-cfg_.brake_gain_n_per_mps * velocity_mps_, -cfg_.max_force_n, cfg_.max_force_n);
  }
  force_n_ = f;
  od_.set(kObjTorqueActual, 0,
          static_cast<std::uint16_t>(
              state_ == S::kOperationEnabled ? cfg_.scaling.torque_permille(f, 32767) : 0));
}

void SimCia402Drive::on_step(TimeNs now) {
  using S = Cia402State;
  const double dt = stepped_ ? std::max(0.0, to_seconds(now - last_step_ns_)) : 0.0;
  stepped_ = true;
  last_step_ns_ = now;
  homing_step(now);
  if (state_ == S::kNotReadyToSwitchOn && nmt_ != NmtState::kBootUp) {
    set_state(S::kSwitchOnDisabled, now);
  }
  if (state_ == S::kQuickStopActive || state_ == S::kFaultReactionActive) {
    const double step = quick_stop_decel_mps2() * dt;
    ramp_v_mps_ =
        std::abs(ramp_v_mps_) <= step ? 0.0 : ramp_v_mps_ - std::copysign(step, ramp_v_mps_);
    update_force();
  }
  const bool at_rest = ramp_v_mps_ == 0.0 && std::abs(velocity_mps_) < 0.005;
  // Quick stop option 1..3: once stopped, switch on disabled (5..7 hold).
  if (state_ == S::kQuickStopActive && at_rest) {
    const std::uint32_t option = od_.get(kObjQuickStopOption, 0);
    if (option >= 1 && option <= 3) set_state(S::kSwitchOnDisabled, now);
  }
  if (state_ == S::kFaultReactionActive && at_rest) set_state(S::kFault, now);
}

}  // namespace craned::drivers::canopen::sim
