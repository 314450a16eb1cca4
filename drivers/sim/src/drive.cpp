#include "craned/drivers/sim/drive.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "craned/drivers/parameter_reader.hpp"
#include "craned/drivers/sim/noise.hpp"
#include "craned/drivers/stall_timeout.hpp"

namespace craned::drivers::sim {
namespace {
constexpr std::uint64_t kPositionStream = 0x706f73;  // "pos"
constexpr std::uint64_t kVelocityStream = 0x76656c;  // "vel"
}  // namespace

SimDrive::SimDrive(std::shared_ptr<SimWorld> world) : world_(std::move(world)) {
  if (!world_) throw std::invalid_argument("SimDrive needs a SimWorld");
}

void SimDrive::configure(const DriverParameters& parameters) {
  config::MapReader r = read_parameters(parameters);
  using config::Range;
  const CraneParams& crane = world_->crane();
  SimDriveConfig c;
  // The drive's mode follows the crane's (crane.drive.mode) unless given.
  c.velocity_mode =
      r.choice_or("mode", to_string(crane.drive.mode), {"force", "velocity"}) == "velocity";
  // The inverter's speed loop (velocity mode): crane.drive's commissioning
  // values unless given here (a test's drive that differs from the model).
  const bool speed_keys =
      r.has("speed_lag_s") || r.has("accel_limit_mps2") || r.has("jerk_limit_mps3");
  if (c.velocity_mode || speed_keys) {
    if (!crane.drive.has_speed_loop && !speed_keys) {
      r.fail("mode",
             "velocity needs the drive's speed loop: crane.drive.speed_lag_s, "
             "accel_limit_mps2 and jerk_limit_mps3 (or the same keys here)");
    }
    const DriveParams& d = crane.drive;
    if (crane.drive.has_speed_loop) {
      c.speed_lag_s = r.number_or("speed_lag_s", d.speed_lag_s, Range::closed(0.001, 2.0));
      c.accel_limit_mps2 =
          r.number_or("accel_limit_mps2", d.accel_limit_mps2, Range::open_closed(0.0, 20.0));
      c.jerk_limit_mps3 =
          r.number_or("jerk_limit_mps3", d.jerk_limit_mps3, Range::open_closed(0.0, 1e4));
    } else {  // no defaults: all three here
      c.speed_lag_s = r.number("speed_lag_s", Range::closed(0.001, 2.0));
      c.accel_limit_mps2 = r.number("accel_limit_mps2", Range::open_closed(0.0, 20.0));
      c.jerk_limit_mps3 = r.number("jerk_limit_mps3", Range::open_closed(0.0, 1e4));
    }
  }
  c.force_limit_n = r.number_or("force_limit_n", crane.force_max_n, Range::open_closed(0.0, 1e7));
  c.velocity_limit_mps =
      r.number_or("velocity_limit_mps", crane.v_max_mps, Range::open_closed(0.0, 20.0));
  c.velocity_gain_n_per_mps = r.number_or("velocity_gain_n_per_mps", c.velocity_gain_n_per_mps,
                                          Range::open_closed(0.0, 1e7));
  c.quick_stop_decel_mps2 =
      r.number_or("quick_stop_decel_mps2", c.quick_stop_decel_mps2, Range::open_closed(0.0, 100.0));
  c.stop_velocity_mps =
      r.number_or("stop_velocity_mps", c.stop_velocity_mps, Range::open_closed(0.0, 1.0));
  c.quick_stop_hold = r.boolean_or("quick_stop_hold", c.quick_stop_hold);
  c.command_timeout_s =
      r.number_or("command_timeout_s", default_stall_timeout_s(crane.period_s), Range::any());
  if (const std::string why = check_stall_timeout(c.command_timeout_s, crane.period_s);
      !why.empty()) {
    r.fail("command_timeout_s", why);
  }
  c.enable_delay_s = r.number_or("enable_delay_s", c.enable_delay_s, Range::closed(0.0, 10.0));
  c.overspeed_mps =
      r.number_or("overspeed_mps", 2.0 * crane.v_max_mps, Range::open_closed(0.0, 50.0));
  c.feedback_period_s =
      r.number_or("feedback_period_s", c.feedback_period_s, Range::open_closed(0.0, 0.1));
  c.feedback_latency_s =
      r.number_or("feedback_latency_s", c.feedback_latency_s, Range::closed(0.0, 0.1));
  c.command_delay_s = r.number_or("command_delay_s", c.command_delay_s, Range::closed(0.0, 0.1));
  c.position_noise_std_m = r.number_or("position_noise_std_m", 0.0, Range::closed(0.0, 1.0));
  c.velocity_noise_std_mps = r.number_or("velocity_noise_std_mps", 0.0, Range::closed(0.0, 1.0));
  c.seed = static_cast<std::uint64_t>(
      r.integer_or("seed", 3, 0, std::numeric_limits<std::int64_t>::max()));
  c.incremental_encoder =
      r.choice_or("encoder", "absolute", {"absolute", "incremental"}) == "incremental";
  if (r.has("reference_switch_x_m")) {
    c.reference_switch_x_m = r.number("reference_switch_x_m", Range::closed(-1e4, 1e4));
  }
  if (!(c.overspeed_mps > c.velocity_limit_mps))
    r.fail("overspeed_mps", "must be above velocity_limit_mps");
  if (c.feedback_period_s + c.feedback_latency_s > world_->history_s()) {
    r.fail("feedback_period_s",
           "plus feedback_latency_s is longer than the simulated world keeps (world.history_s)");
  }
  r.finish();
  configure(c);
}

void SimDrive::configure(const SimDriveConfig& c) {
  if (!(c.feedback_period_s > 0.0) ||
      c.feedback_period_s + c.feedback_latency_s > world_->history_s() ||
      !(c.overspeed_mps > c.velocity_limit_mps) || !(c.feedback_latency_s >= 0.0) ||
      !(c.command_delay_s >= 0.0 && c.command_delay_s <= 0.1) || !(c.speed_lag_s > 0.0) ||
      !(c.accel_limit_mps2 > 0.0) || !(c.jerk_limit_mps3 > 0.0)) {
    throw std::invalid_argument(
        "SimDrive: feedback period, latency, delay, speed limits or speed loop out of range");
  }
  if (const std::string why = check_stall_timeout(c.command_timeout_s, world_->crane().period_s);
      !why.empty()) {
    throw std::invalid_argument("SimDrive: command_timeout_s " + why);
  }
  config_ = c;
  period_ns_ = std::max<TimeNs>(1, from_seconds(c.feedback_period_s));
  latency_ns_ = from_seconds(c.feedback_latency_s);
  command_delay_ns_ = from_seconds(c.command_delay_s);
  command_timeout_ns_ = std::max<TimeNs>(1, from_seconds(c.command_timeout_s));
  timeout_at_.reset();
  fault_code_ = 0;
  state_ = DriveState::kDisabled;
  Actuator& a = world_->actuator();
  a.gain_n_per_mps = c.velocity_gain_n_per_mps;
  a.decel_mps2 = c.quick_stop_decel_mps2;
  a.feedforward_mass_kg = world_->crane().trolley_mass_kg + world_->crane().payload_mass_kg;
  a.force_limit_n = c.force_limit_n;
  a.rest_velocity_mps = c.stop_velocity_mps;
  a.speed_loop.speed_lag_s = c.speed_lag_s;
  a.speed_loop.accel_limit_mps2 = c.accel_limit_mps2;
  a.speed_loop.jerk_limit_mps3 = c.jerk_limit_mps3;
  power_off();
  configured_ = true;
}

Result SimDrive::activate(TimeNs now) {
  if (!configured_) return Result::failure("sim trolley drive: activate() before configure()");
  world_->advance_to(now);
  if (state_ == DriveState::kFault) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "sim trolley drive: in fault 0x%04X, needs fault_reset()",
                  fault_code_);
    return Result::failure(buf);
  }
  active_ = true;
  // An incremental encoder counts from where the trolley stands; the
  // reference of an earlier activation is gone.
  zero_m_ = config_.incremental_encoder ? world_->state()[kX] : 0.0;
  homing_ = DriveHoming::kIdle;
  homing_stopping_ = false;
  power_on(now);
  return Result::success();
}

void SimDrive::deactivate(TimeNs now) {
  update(now);
  // A latched fault (a command timeout still ramping, too) stays latched.
  state_ = fault_code_ != 0 ? DriveState::kFault : DriveState::kDisabled;
  power_off();
  active_ = false;
}

void SimDrive::power_off() {
  Actuator& a = world_->actuator();
  a.clear_pending();
  a.mode = Actuator::Mode::kOff;
  a.force_n = 0.0;
  a.velocity_mps = 0.0;
  a.command_deadline_ns = Actuator::kNoDeadline;
  a.timed_out_at_ns = Actuator::kNoDeadline;
}

void SimDrive::power_on(TimeNs now) {
  state_ = DriveState::kEnabled;
  Actuator& a = world_->actuator();
  a.clear_pending();
  a.mode = config_.velocity_mode ? Actuator::Mode::kVelocity : Actuator::Mode::kForce;
  a.force_n = 0.0;
  a.velocity_mps = 0.0;
  a.accel_mps2 = 0.0;
  a.timed_out_at_ns = Actuator::kNoDeadline;
  arm_deadline(now);
}

void SimDrive::arm_deadline(TimeNs now) {
  world_->actuator().command_deadline_ns = now + command_timeout_ns_;
}

void SimDrive::trip(std::uint32_t code) {
  state_ = DriveState::kFault;
  fault_code_ = code;
  power_off();
}

Result SimDrive::configure_homing(const HomingParameters& h) {
  if (!(h.switch_speed_mps > 0.0) || !(h.switch_speed_mps <= config_.velocity_limit_mps) ||
      !(h.acceleration_mps2 > 0.0) || !(h.timeout_s > 0.0) || !std::isfinite(h.home_offset_m)) {
    return Result::failure(
        "sim trolley drive: homing speed must be in (0, velocity_limit_mps], acceleration and "
        "timeout positive, home offset finite");
  }
  homing_params_ = h;
  homing_configured_ = true;
  return Result::success();
}

bool SimDrive::start_homing(TimeNs now) {
  update(now);
  if (!active_ || !homing_configured_ || state_ != DriveState::kEnabled ||
      homing_ == DriveHoming::kRunning ||
      std::abs(world_->state()[kV]) > config_.stop_velocity_mps) {
    return false;
  }
  homing_ = DriveHoming::kRunning;
  homing_stopping_ = false;
  homing_deadline_ns_ = now + from_seconds(homing_params_.timeout_s);
  Actuator& a = world_->actuator();
  a.clear_pending();
  a.mode = Actuator::Mode::kVelocity;
  a.speed_loop.accel_limit_mps2 =
      std::min(config_.accel_limit_mps2, homing_params_.acceleration_mps2);
  a.accel_mps2 = 0.0;
  a.velocity_mps = 0.0;
  homing_step(now);
  return true;
}

void SimDrive::forget_homing(TimeNs now) {
  update(now);
  if (homing_ == DriveHoming::kRunning) homing_fail();
  zero_m_ = world_->state()[kX];
  homing_ = DriveHoming::kIdle;
}

void SimDrive::homing_fail() {
  homing_ = DriveHoming::kError;
  homing_stopping_ = false;
  world_->actuator().speed_loop.accel_limit_mps2 = config_.accel_limit_mps2;
  if (state_ == DriveState::kEnabled) {
    // Stopped on the quick-stop ramp and held there, latched like a command timeout.
    state_ = DriveState::kQuickStop;
    fault_code_ = kFaultHoming;
    world_->actuator().begin_quick_stop(world_->state()[kV], false);
  } else if (fault_code_ == 0) {
    fault_code_ = kFaultHoming;
    if (state_ != DriveState::kQuickStop) state_ = DriveState::kFault;
  }
}

void SimDrive::homing_step(TimeNs now) {
  if (homing_ != DriveHoming::kRunning) return;
  if (state_ != DriveState::kEnabled || now > homing_deadline_ns_) {
    homing_fail();
    return;
  }
  Actuator& a = world_->actuator();
  const double x = world_->state()[kX];
  const double v = world_->state()[kV];
  if (!homing_stopping_) {
    const double to_switch = config_.reference_switch_x_m ? *config_.reference_switch_x_m - x : 0.0;
    // Passed (or on) the switch: the position is referenced at the switch itself.
    const bool reached = !config_.reference_switch_x_m || std::abs(to_switch) <= 1e-9 ||
                         (a.velocity_mps != 0.0 && to_switch * a.velocity_mps <= 0.0);
    if (reached) {
      const double at = config_.reference_switch_x_m ? *config_.reference_switch_x_m : x;
      zero_m_ = at - homing_params_.home_offset_m;
      homing_stopping_ = true;
      a.velocity_mps = 0.0;
    } else {
      a.velocity_mps = std::copysign(homing_params_.switch_speed_mps, to_switch);
    }
  }
  if (homing_stopping_ && std::abs(v) <= config_.stop_velocity_mps) {
    homing_ = DriveHoming::kAttained;
    homing_stopping_ = false;
    a.speed_loop.accel_limit_mps2 = config_.accel_limit_mps2;
    power_on(now);  // back under command, at rest
  }
}

void SimDrive::update(TimeNs now) {
  world_->advance_to(now);
  const double v = world_->state()[kV];
  Actuator& a = world_->actuator();
  if (state_ == DriveState::kEnabled && a.timed_out_at_ns != Actuator::kNoDeadline) {
    // The world switched the power stage to the ramp at the deadline's tick.
    state_ = DriveState::kQuickStop;
    fault_code_ = kFaultCommandTimeout;
    timeout_at_ = a.timed_out_at_ns;
    a.timed_out_at_ns = Actuator::kNoDeadline;
  }
  if (state_ == DriveState::kEnabling &&
      now - enable_requested_at_ >= from_seconds(config_.enable_delay_s)) {
    power_on(now);
  }
  if (state_ == DriveState::kQuickStop && a.mode == Actuator::Mode::kOff) {
    // The ramp ended at rest (at the tick the world stored in stopped_at_ns).
    state_ = DriveState::kDisabled;
    power_off();
  }
  if ((state_ == DriveState::kEnabled || state_ == DriveState::kQuickStop) &&
      std::abs(v) > config_.overspeed_mps) {
    trip(kFaultOverspeed);
  }
  if (homing_ == DriveHoming::kRunning) homing_step(now);
}

void SimDrive::enable(TimeNs now) {
  update(now);
  if (!active_ || state_ != DriveState::kDisabled) return;
  state_ = DriveState::kEnabling;
  enable_requested_at_ = now;
  update(now);  // a zero delay enables at once
}

void SimDrive::disable(TimeNs now) {
  update(now);
  if (homing_ == DriveHoming::kRunning) homing_fail();
  // A latched fault (a command timeout still ramping, too) stays latched.
  state_ = fault_code_ != 0 ? DriveState::kFault : DriveState::kDisabled;
  power_off();
}

void SimDrive::quick_stop(TimeNs now) {
  update(now);
  if (homing_ == DriveHoming::kRunning) {
    homing_fail();  // aborted: on the quick-stop ramp already
    return;
  }
  if (state_ == DriveState::kEnabled) {
    state_ = DriveState::kQuickStop;
    const double v = world_->state()[kV];
    if (std::abs(v) <= config_.stop_velocity_mps && !config_.quick_stop_hold) {
      state_ = DriveState::kDisabled;  // already at rest: done at once
      power_off();
      return;
    }
    world_->actuator().begin_quick_stop(v, !config_.quick_stop_hold);
  } else if (state_ == DriveState::kEnabling) {
    state_ = DriveState::kDisabled;
    power_off();
  }
}

void SimDrive::fault_reset(TimeNs now) {
  update(now);
  // A command timeout is acknowledged once its ramp is through (held at rest).
  const Actuator& a = world_->actuator();
  const bool timeout_at_rest = state_ == DriveState::kQuickStop && fault_code_ != 0 &&
                               a.velocity_mps == 0.0 &&
                               std::abs(world_->state()[kV]) <= config_.stop_velocity_mps;
  if (state_ != DriveState::kFault && !timeout_at_rest) return;
  state_ = DriveState::kDisabled;
  fault_code_ = 0;
  power_off();
}

void SimDrive::inject_fault(TimeNs now, std::uint32_t code) {
  world_->advance_to(now);
  trip(code);
  if (homing_ == DriveHoming::kRunning) homing_ = DriveHoming::kError;
}

void SimDrive::command_force(TimeNs now, double force_n) {
  update(now);
  if (!active_ || state_ != DriveState::kEnabled) return;
  if (homing_ == DriveHoming::kRunning) {
    arm_deadline(now);  // the drive moves by itself; the caller's commands still feed it
    return;
  }
  if (config_.velocity_mode) {
    ++rejected_commands_;
    return;
  }
  if (!std::isfinite(force_n)) {
    trip(kFaultCommandNotFinite);
    return;
  }
  const double f = std::clamp(force_n, -config_.force_limit_n, config_.force_limit_n);
  arm_deadline(now);
  if (command_delay_ns_ == 0) {
    world_->actuator().force_n = f;
  } else if (!world_->actuator().schedule_force(now + command_delay_ns_, f)) {
    ++dropped_commands_;
  }
}

void SimDrive::command_velocity(TimeNs now, double velocity_mps) {
  update(now);
  if (!active_ || state_ != DriveState::kEnabled) return;
  if (homing_ == DriveHoming::kRunning) {
    arm_deadline(now);
    return;
  }
  if (!config_.velocity_mode) {
    ++rejected_commands_;
    return;
  }
  if (!std::isfinite(velocity_mps)) {
    trip(kFaultCommandNotFinite);
    return;
  }
  arm_deadline(now);
  world_->actuator().velocity_mps =
      std::clamp(velocity_mps, -config_.velocity_limit_mps, config_.velocity_limit_mps);
}

DriveFeedback SimDrive::read(TimeNs now) {
  update(now);
  DriveFeedback fb;
  fb.state = state_;
  fb.fault_code = fault_code_;
  const std::int64_t k = std::max<TimeNs>(0, now - latency_ns_ - world_->epoch()) / period_ns_;
  const TimeNs stamp = world_->epoch() + k * period_ns_;
  const State& s = world_->state_at(stamp);
  const auto id = static_cast<std::uint64_t>(k);
  fb.position_m = s[kX] - zero_m_;
  fb.velocity_mps = s[kV];
  fb.homing = homing_;
  if (config_.position_noise_std_m > 0.0) {
    fb.position_m += config_.position_noise_std_m * gaussian(config_.seed, kPositionStream, id);
  }
  if (config_.velocity_noise_std_mps > 0.0) {
    fb.velocity_mps += config_.velocity_noise_std_mps * gaussian(config_.seed, kVelocityStream, id);
  }
  fb.force_n = world_->force_at(stamp);
  fb.header.stamp_ns = stamp;
  fb.header.sequence = static_cast<std::uint32_t>(k + 1);
  fb.header.valid = active_;
  return fb;
}

}  // namespace craned::drivers::sim
