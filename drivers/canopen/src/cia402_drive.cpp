#include "craned/drivers/canopen/cia402_drive.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/parameter_reader.hpp"
#include "craned/drivers/stall_timeout.hpp"

namespace craned::drivers::canopen {
namespace {

constexpr TimeNs kMs = 1'000'000;
constexpr int kMaxFramesPerDrain = 256;
constexpr int kSendFailuresToFault = 3;

// PDO configuration objects.
constexpr std::uint16_t kRpdo1Comm = 0x1400;
constexpr std::uint16_t kRpdo1Map = 0x1600;
constexpr std::uint16_t kTpdo1Comm = 0x1800;
constexpr std::uint16_t kTpdo1Map = 0x1A00;
constexpr std::uint16_t kTpdo2Comm = 0x1801;
constexpr std::uint16_t kTpdo2Map = 0x1A01;
constexpr std::uint32_t kPdoInvalid = 0x80000000U;
constexpr std::uint8_t kTransmissionEvent = 255;

constexpr std::uint32_t map_entry(std::uint16_t index, std::uint8_t sub, std::uint8_t bits) {
  return (static_cast<std::uint32_t>(index) << 16) | (static_cast<std::uint32_t>(sub) << 8) | bits;
}

struct SdoWrite {
  std::uint16_t index;
  std::uint8_t sub;
  std::uint32_t value;
  std::uint8_t size;
};

}  // namespace

const char* fault_text(std::uint32_t code) {
  switch (code) {
    case 0:
      return "no fault";
    case kFaultDriveFaultState:
      return "drive reports fault (no EMCY)";
    case kFaultHeartbeatLost:
      return "drive heartbeat lost";
    case kFaultHeartbeatNeverSeen:
      return "drive heartbeat never seen";
    case kFaultFeedbackStale:
      return "drive feedback (TPDO) stale";
    case kFaultBusOff:
      return "CAN bus-off";
    case kFaultBusRestarted:
      return "CAN controller restarted (re-activate)";
    case kFaultSendFailed:
      return "CAN send failed repeatedly";
    case kFaultBusReadError:
      return "CAN read error (interface down?)";
    case kFaultEnableTimeout:
      return "drive did not reach operation enabled in time";
    case kFaultLeftOperation:
      return "drive left operation enabled by itself";
    case kFaultNodeNotOperational:
      return "drive NMT state is not operational";
    case kFaultDriveRebooted:
      return "drive rebooted (re-activate)";
    case kFaultHomingError:
      return "homing error (statusword bit 13)";
    case kFaultHomingTimeout:
      return "homing did not finish in time";
    case kFaultHomingMode:
      return "homing: mode of operation 0x6060 could not be switched";
    case kFaultHomingAborted:
      return "homing aborted (quick stop or disable)";
    default:
      return code <= 0xFFFF ? emcy_text(static_cast<std::uint16_t>(code)) : "unknown fault";
  }
}

std::optional<TimeoutProblem> check_cia402_timeouts(const Cia402Config& c, double T) {
  const auto ms = [](double s) { return std::to_string(static_cast<long>(std::lround(s * 1e3))); };
  if (std::string why = check_stall_timeout(c.rpdo_timeout_ms * 1e-3, T); !why.empty()) {
    return TimeoutProblem{"rpdo_timeout_ms", std::to_string(c.rpdo_timeout_ms) + " ms " + why};
  }
  if (std::string why = check_stall_timeout(c.drive_consumer_timeout_ms * 1e-3, T); !why.empty()) {
    return TimeoutProblem{"drive_consumer_timeout_ms",
                          std::to_string(c.drive_consumer_timeout_ms) + " ms " + why};
  }
  if (c.drive_consumer_timeout_ms < 2 * c.heartbeat_period_ms) {
    return TimeoutProblem{"drive_consumer_timeout_ms",
                          "= " + std::to_string(c.drive_consumer_timeout_ms) +
                              ": must be at least twice heartbeat_period_ms (" +
                              std::to_string(c.heartbeat_period_ms) + ")"};
  }
  // Our heartbeat goes out on the loop's first call at least
  // heartbeat_period_ms after the previous one: up to a period later, plus a
  // period of jitter.
  const double gap_s = c.heartbeat_period_ms * 1e-3 + 2.0 * T;
  if (c.drive_consumer_timeout_ms * 1e-3 < gap_s - 1e-9) {
    return TimeoutProblem{"drive_consumer_timeout_ms",
                          "= " + std::to_string(c.drive_consumer_timeout_ms) +
                              ": must be at least heartbeat_period_ms + 2 loop periods (" +
                              ms(gap_s) +
                              " ms): the control thread sends our heartbeat, at most once a cycle"};
  }
  return std::nullopt;
}

Cia402Config read_cia402_config(config::MapReader& p, double T) {
  if (!(T > 0.0) || !std::isfinite(T)) {
    p.fail("node_id",
           "the control loop's period is unknown: the drive's stall timeouts cannot "
           "be checked (internal: DriverEnvironment.loop_period_s)");
  }
  const auto periods_ms = [T](double n) {
    return static_cast<std::int64_t>(std::ceil(n * T * 1e3 - 1e-6));
  };
  Cia402Config c;
  c.interface = p.string("interface");
  if (c.interface.empty() || c.interface.size() > 15) {
    p.fail("interface",
           "'" + c.interface + "' must be a network interface name of 1..15 characters");
  }
  c.can_log = read_can_log_key(p);
  c.node_id = static_cast<std::uint8_t>(p.integer("node_id", kMinNodeId, kMaxNodeId));
  c.master_node_id =
      static_cast<std::uint8_t>(p.integer_or("master_node_id", 127, kMinNodeId, kMaxNodeId));
  if (c.master_node_id == c.node_id) {
    p.fail("master_node_id",
           "= " + std::to_string(c.master_node_id) + ": must differ from node_id");
  }
  const std::string mode = p.choice("mode", {"cst", "csv"});
  c.mode = mode == "cst" ? kModeCst : kModeCsv;
  c.scaling.drum_radius_m = p.number("drum_radius_m", config::Range::positive());
  c.scaling.gear_ratio = p.number("gear_ratio", config::Range::positive());
  c.scaling.rated_torque_nm = p.number("rated_torque_nm", config::Range::positive());
  c.scaling.counts_per_motor_rev =
      static_cast<double>(p.integer("counts_per_motor_rev", 1, 1 << 30));
  c.scaling.direction = p.boolean_or("invert_direction", false) ? -1.0 : 1.0;
  if (c.mode == kModeCst) {
    c.max_torque_permille =
        static_cast<std::int16_t>(p.integer_or("max_torque_permille", 1000, 1, 32767));
  } else {
    c.max_velocity_mps = p.number("max_velocity_mps", config::Range::positive());
    c.csv_mass_kg = p.number("csv_mass_kg", config::Range::positive());
  }
  c.quick_stop_option = static_cast<std::int16_t>(p.integer_or("quick_stop_option", 2, 0, 8));
  if (p.has("abort_connection_option")) {
    const std::int64_t a = p.integer("abort_connection_option", 0, 3);
    if (a == 0) {
      p.fail("abort_connection_option",
             "= 0 (no action): the drive would go on with its last command when craned stalls or "
             "dies; use 1 (fault), 2 (disable voltage) or 3 (quick stop)");
    }
    c.abort_connection_option = static_cast<std::int16_t>(a);
  }
  if (p.has("quick_stop_decel_mps2")) {
    c.quick_stop_decel_mps2 =
        p.number("quick_stop_decel_mps2", config::Range::open_closed(0.0, 100.0));
  }
  c.heartbeat_period_ms = static_cast<std::uint16_t>(p.integer_or(
      "heartbeat_period_ms", std::clamp<std::int64_t>(periods_ms(2), 10, 1000), 10, 1000));
  c.drive_consumer_timeout_ms = static_cast<std::uint16_t>(
      p.integer_or("drive_consumer_timeout_ms", periods_ms(7), 1, 65535));
  c.rpdo_timeout_ms = static_cast<std::uint16_t>(
      p.integer_or("rpdo_timeout_ms", periods_ms(kStallTimeoutDefaultPeriods), 1, 65535));
  c.drive_heartbeat_period_ms =
      static_cast<std::uint16_t>(p.integer_or("drive_heartbeat_period_ms", 100, 10, 1000));
  c.drive_heartbeat_timeout_ms =
      static_cast<std::uint16_t>(p.integer_or("drive_heartbeat_timeout_ms", 350, 20, 65535));
  if (c.drive_heartbeat_timeout_ms < 2 * c.drive_heartbeat_period_ms) {
    p.fail("drive_heartbeat_timeout_ms",
           "= " + std::to_string(c.drive_heartbeat_timeout_ms) +
               ": must be at least twice drive_heartbeat_period_ms (" +
               std::to_string(c.drive_heartbeat_period_ms) + ")");
  }
  c.feedback_period_ms =
      static_cast<std::uint16_t>(p.integer_or("feedback_period_ms", 10, 1, 1000));
  c.feedback_stale_ms =
      static_cast<std::uint16_t>(p.integer_or("feedback_stale_ms", 150, 2, 10000));
  if (c.feedback_stale_ms < 2 * c.feedback_period_ms) {
    p.fail("feedback_stale_ms", "= " + std::to_string(c.feedback_stale_ms) +
                                    ": must be at least twice feedback_period_ms (" +
                                    std::to_string(c.feedback_period_ms) + ")");
  }
  c.sync_period_ms = static_cast<std::uint16_t>(p.integer_or("sync_period_ms", 0, 0, 1000));
  c.sdo_timeout_ms = static_cast<std::uint16_t>(p.integer_or("sdo_timeout_ms", 100, 5, 5000));
  c.enable_timeout_ms =
      static_cast<std::uint16_t>(p.integer_or("enable_timeout_ms", 1000, 10, 30000));
  c.configure_pdos = p.boolean_or("configure_pdos", true);
  if (const auto problem = check_cia402_timeouts(c, T)) p.fail(problem->key, problem->why);
  p.finish();
  return c;
}

Cia402Drive::Cia402Drive(DriverEnvironment env) : env_(std::move(env)) {}
Cia402Drive::~Cia402Drive() {
  close_bus();
}

void Cia402Drive::configure(const DriverParameters& parameters) {
  config::MapReader params = read_parameters(parameters);
  configure(read_cia402_config(params, env_.loop_period_s));
}

void Cia402Drive::configure(const Cia402Config& config) {
  if (const auto problem = check_cia402_timeouts(config, env_.loop_period_s)) {
    throw std::invalid_argument("canopen_cia402: " + problem->key + " " + problem->why);
  }
  close_bus();
  cfg_ = config;
  configured_ = true;
}

void Cia402Drive::close_bus() {
  bus_.reset();
  active_ = false;
}

// ---------------------------------------------------------------- receive

void Cia402Drive::on_frame(const CanFrame& f, TimeNs now) {
  (void)now;
  if (f.is_error()) {
    const std::uint64_t restarts = health_.restart_count();
    if (!health_.on_error_frame(f)) ++counters_.malformed_frames;
    if (health_.restart_count() != restarts && active_) {
      needs_reactivation_ = true;
      latch(kFaultBusRestarted);
    }
    return;
  }
  if (!f.is_standard_data()) {  // RTR or 29-bit: CANopen uses neither here
    ++counters_.malformed_frames;
    return;
  }
  const std::uint16_t id = f.cob_id();
  const std::uint8_t n = cfg_.node_id;
  if (id == kCobTpdo1 + n) {
    // Position and velocity, sampled together by the drive: one stamp for both.
    if (f.len != 8) {
      ++counters_.malformed_frames;
      return;
    }
    position_counts_ = get_i32(&f.data[0]);
    velocity_counts_ = get_i32(&f.data[4]);
    tpdo1_ns_ = f.stamp_ns;
    have_tpdo1_ = true;
    ++sequence_;
    ++counters_.tpdo1_received;
  } else if (id == kCobTpdo2 + n) {
    if (f.len != 4) {
      ++counters_.malformed_frames;
      return;
    }
    statusword_ = get_u16(&f.data[0]);
    drive_state_ = decode_statusword(statusword_);
    torque_permille_ = get_i16(&f.data[2]);
    tpdo2_ns_ = f.stamp_ns;
    have_tpdo2_ = true;
    ++counters_.tpdo2_received;
  } else if (id == kCobEmcy + n) {
    const auto e = decode_emcy(f, n);
    if (!e) {
      ++counters_.malformed_frames;
      return;
    }
    ++counters_.emcy_received;
    if (e->is_reset()) {
      emcy_active_ = false;
    } else {
      emcy_active_ = true;
      last_emcy_ = e->code;
      latch(e->code);
    }
  } else if (id == kCobHeartbeat + n) {
    const std::uint64_t boots = hb_consumer_.boot_ups();
    const std::uint64_t bad = hb_consumer_.malformed();
    hb_consumer_.on_frame(f);
    if (hb_consumer_.malformed() != bad) ++counters_.malformed_frames;
    if (hb_consumer_.boot_ups() != boots && active_) {
      needs_reactivation_ = true;
      latch(kFaultDriveRebooted);
    }
  } else if (id == kCobSdoTx + n) {
    if (f.len != 8) ++counters_.malformed_frames;
    sdo_.on_frame(f);
  } else {
    ++counters_.unexpected_frames;
  }
}

void Cia402Drive::drain(TimeNs now) {
  if (!bus_) return;
  const DrainResult r = drain_bus(*bus_, now, kMaxFramesPerDrain,
                                  [this, now](const CanFrame& f) { on_frame(f, now); });
  counters_.malformed_frames += static_cast<std::uint64_t>(r.malformed);
  if (r.read_error) bus_read_error_ = true;
}

// ---------------------------------------------------------------- supervision

TxStatus Cia402Drive::tx(const CanFrame& f) {
  const TxStatus st = bus_ ? bus_->send(f) : TxStatus::kError;
  if (st == TxStatus::kOk) {
    consecutive_send_failures_ = 0;
  } else {
    ++counters_.send_failures;
    ++consecutive_send_failures_;
  }
  return st;
}

std::uint32_t Cia402Drive::current_cause(TimeNs now) const {
  if (bus_read_error_) return kFaultBusReadError;
  if (health_.bus_off()) return kFaultBusOff;
  if (consecutive_send_failures_ >= kSendFailuresToFault) return kFaultSendFailed;
  if (drive_state_ == Cia402State::kFault || drive_state_ == Cia402State::kFaultReactionActive) {
    return emcy_active_ ? last_emcy_ : kFaultDriveFaultState;
  }
  if (emcy_active_) return last_emcy_;
  if (!active_) return 0;
  switch (hb_consumer_.status(now)) {
    case HeartbeatConsumer::Status::kNeverSeen:
      return kFaultHeartbeatNeverSeen;
    case HeartbeatConsumer::Status::kLost:
      return kFaultHeartbeatLost;
    default:
      break;
  }
  if (hb_consumer_.last_state() && *hb_consumer_.last_state() != NmtState::kOperational) {
    return kFaultNodeNotOperational;
  }
  const TimeNs stale = cfg_.feedback_stale_ms * kMs;
  if (!have_tpdo1_ || !have_tpdo2_ || now - tpdo1_ns_ > stale || now - tpdo2_ns_ > stale) {
    return kFaultFeedbackStale;
  }
  return 0;
}

void Cia402Drive::latch(std::uint32_t code) {
  if (fault_code_ == 0) fault_code_ = code;  // keep the first cause
  // A reboot loses the reference; so does a restarted bus (the drive may
  // have been reset meanwhile): homed again only after a new homing.
  if (code == kFaultDriveRebooted || code == kFaultBusRestarted) homing_ = DriveHoming::kIdle;
  if (homing_phase_ != HomingPhase::kIdle && homing_phase_ != HomingPhase::kRecover) {
    homing_ = DriveHoming::kError;
    homing_phase_ = HomingPhase::kRecover;
    homing_recover_sent_ = false;
  }
  want_ = Want::kDisabled;
  was_enabled_ = false;
  reset_window_until_ns_ = 0;
}

void Cia402Drive::supervise(TimeNs now) {
  const std::uint32_t cause = current_cause(now);
  if (fault_code_ != 0) {
    // Cleared only inside the window opened by fault_reset(), once nothing is wrong.
    if (!needs_reactivation_ && now <= reset_window_until_ns_ && cause == 0 &&
        homing_phase_ == HomingPhase::kIdle) {
      fault_code_ = 0;
      reset_window_until_ns_ = 0;
    }
    return;
  }
  if (cause != 0) {
    latch(cause);
    return;
  }
  if (want_ == Want::kEnabled) {
    if (drive_state_ == Cia402State::kOperationEnabled) {
      was_enabled_ = true;
    } else if (was_enabled_) {
      latch(kFaultLeftOperation);
    } else if (now > enable_deadline_ns_) {
      latch(kFaultEnableTimeout);
    }
  }
}

// ---------------------------------------------------------------- transmit

std::uint16_t Cia402Drive::choose_controlword() const {
  if (reset_edge_pending_) {
    // Bit 7 acts on its rising edge: make sure the previous word had it low.
    return (sent_cw_ & kCwFaultReset) ? kCwDisableVoltage : kCwFaultReset;
  }
  const bool moving = drive_state_ == Cia402State::kOperationEnabled ||
                      drive_state_ == Cia402State::kQuickStopActive;
  if (fault_code_ != 0 || want_ == Want::kQuickStop) {
    // Stop on the drive's quick-stop ramp while it can still ramp, else hold
    // the voltage off.
    if (want_ == Want::kQuickStop || moving) return kCwQuickStop;
    return kCwDisableVoltage;
  }
  if (want_ == Want::kEnabled) {
    const std::uint16_t cw = enable_walk_controlword(drive_state_);
    if (cw == kCwEnableOperation && homing_phase_ == HomingPhase::kRunning) {
      return cw | kCwHomingStart;
    }
    return cw;
  }
  return kCwDisableVoltage;
}

void Cia402Drive::send_rpdo(TimeNs now, bool always) {
  (void)now;
  if (!bus_) return;
  const std::uint16_t cw = choose_controlword();
  if (!always && cw_sent_once_ && cw == sent_cw_) return;
  const bool drive_targets =
      fault_code_ == 0 && want_ == Want::kEnabled && homing_phase_ == HomingPhase::kIdle &&
      drive_state_ == Cia402State::kOperationEnabled && cw == kCwEnableOperation;
  CanFrame f;
  f.can_id = kCobRpdo1 + cfg_.node_id;
  put_u16(&f.data[0], cw);
  if (cfg_.mode == kModeCst) {
    const std::int16_t t =
        drive_targets ? cfg_.scaling.torque_permille(target_force_n_, cfg_.max_torque_permille) : 0;
    put_u16(&f.data[2], static_cast<std::uint16_t>(t));
    f.len = 4;
  } else {
    const std::int32_t v =
        drive_targets ? cfg_.scaling.velocity_counts_per_s(target_velocity_mps_) : 0;
    put_u32(&f.data[2], static_cast<std::uint32_t>(v));
    f.len = 6;
  }
  if (tx(f) == TxStatus::kOk) {
    sent_cw_ = cw;
    cw_sent_once_ = true;
    rpdo_since_read_ = true;
    ++counters_.rpdo_sent;
    if (cw == kCwFaultReset) reset_edge_pending_ = false;
  }
}

void Cia402Drive::produce(TimeNs now) {
  if (!bus_) return;
  if (hb_producer_.step(now, *bus_) != TxStatus::kOk) {
    ++counters_.send_failures;
    ++consecutive_send_failures_;
  }
  if (active_ && sync_.step(now, *bus_) != TxStatus::kOk) {
    ++counters_.send_failures;
    ++consecutive_send_failures_;
  }
}

void Cia402Drive::after_drain(TimeNs now) {
  produce(now);
  supervise(now);
  if (active_) homing_step(now);
  send_rpdo(now, false);
}

// ---------------------------------------------------------------- homing

Result Cia402Drive::configure_homing(const HomingParameters& h) {
  if (h.method < -128 || h.method > 127 || h.method == 0 || !(h.switch_speed_mps > 0.0) ||
      !(h.zero_speed_mps > 0.0) || !(h.acceleration_mps2 > 0.0) || !(h.timeout_s > 0.0) ||
      !std::isfinite(h.home_offset_m)) {
    return Result::failure(
        "canopen_cia402: homing method must be -128..127 and not 0, speeds, acceleration and "
        "timeout positive, home offset finite");
  }
  homing_params_ = h;
  homing_configured_ = true;
  return Result::success();
}

bool Cia402Drive::start_homing(TimeNs now) {
  service(now);
  if (!active_ || !bus_ || !homing_configured_ || fault_code_ != 0 || want_ != Want::kEnabled ||
      drive_state_ != Cia402State::kOperationEnabled || homing_phase_ != HomingPhase::kIdle ||
      sdo_.state() == SdoClient::State::kBusy) {
    ++counters_.ignored_commands;
    return false;
  }
  target_force_n_ = 0.0;
  target_velocity_mps_ = 0.0;
  homing_ = DriveHoming::kRunning;
  homing_phase_ = HomingPhase::kSetMode;
  homing_deadline_ns_ = now + from_seconds(homing_params_.timeout_s);
  if (!sdo_.start_download(now, *bus_, kObjModeOfOperation, 0,
                           static_cast<std::uint8_t>(kModeHoming), 1)) {
    homing_fail(kFaultHomingMode);
    return true;
  }
  send_rpdo(now, true);
  return true;
}

void Cia402Drive::homing_fail(std::uint32_t code) {
  latch(code);  // the drive stops (quick stop / disable voltage); homing_ = kError, kRecover
  homing_ = DriveHoming::kError;
  homing_phase_ = HomingPhase::kRecover;
  homing_recover_sent_ = false;
}

void Cia402Drive::homing_step(TimeNs now) {
  if (homing_phase_ == HomingPhase::kIdle) return;
  sdo_.step(now, *bus_);
  const SdoClient::State sdo = sdo_.state();
  if (homing_phase_ == HomingPhase::kRecover) {
    // Back to the cyclic mode so that a fault reset can bring the drive
    // under command again; until then the latch cannot be cleared.
    if (sdo == SdoClient::State::kBusy) return;
    if (!homing_recover_sent_) {
      homing_recover_sent_ = sdo_.start_download(now, *bus_, kObjModeOfOperation, 0,
                                                 static_cast<std::uint8_t>(cfg_.mode), 1);
      if (!homing_recover_sent_) needs_reactivation_ = true;  // cannot even ask: re-activate
      return;
    }
    if (sdo == SdoClient::State::kFailed) needs_reactivation_ = true;
    homing_phase_ = HomingPhase::kIdle;
    return;
  }
  if (now > homing_deadline_ns_) {
    homing_fail(kFaultHomingTimeout);
    return;
  }
  if (sdo == SdoClient::State::kFailed) {
    homing_fail(kFaultHomingMode);
    return;
  }
  switch (homing_phase_) {
    case HomingPhase::kSetMode:
    case HomingPhase::kRestoreMode:
      if (sdo != SdoClient::State::kDone) return;
      homing_phase_ = homing_phase_ == HomingPhase::kSetMode ? HomingPhase::kCheckMode
                                                             : HomingPhase::kCheckRestore;
      if (!sdo_.start_upload(now, *bus_, kObjModeDisplay, 0)) homing_fail(kFaultHomingMode);
      return;
    case HomingPhase::kCheckMode:
    case HomingPhase::kCheckRestore: {
      if (sdo != SdoClient::State::kDone) return;
      const bool to_homing = homing_phase_ == HomingPhase::kCheckMode;
      const auto want = to_homing ? kModeHoming : cfg_.mode;
      if (static_cast<std::int8_t>(sdo_.value() & 0xFF) != want) {
        homing_fail(kFaultHomingMode);
        return;
      }
      if (to_homing) {
        homing_phase_ = HomingPhase::kRunning;  // bit 4 rises with the next controlword
        homing_tpdo2_mark_ = counters_.tpdo2_received;
      } else {
        homing_phase_ = HomingPhase::kIdle;
        homing_ = DriveHoming::kAttained;
      }
      return;
    }
    case HomingPhase::kRunning: {
      // Only statuswords sampled after the drive saw bit 4 (two TPDO2 later:
      // one may have been on its way) tell about this homing.
      if (counters_.tpdo2_received < homing_tpdo2_mark_ + 2) return;
      if (statusword_ & kSwHomingError) {
        homing_fail(kFaultHomingError);
        return;
      }
      if ((statusword_ & kSwHomingAttained) && (statusword_ & kSwTargetReached)) {
        homing_phase_ = HomingPhase::kRestoreMode;  // bit 4 falls with the next controlword
        if (!sdo_.start_download(now, *bus_, kObjModeOfOperation, 0,
                                 static_cast<std::uint8_t>(cfg_.mode), 1)) {
          homing_fail(kFaultHomingMode);
        }
      }
      return;
    }
    default:
      return;
  }
}

void Cia402Drive::service(TimeNs now) {
  drain(now);
  after_drain(now);
}

// ---------------------------------------------------------------- lifecycle

Result Cia402Drive::fail_activation(TimeNs now, const std::string& why) {
  (void)now;
  if (bus_) {
    want_ = Want::kDisabled;
    send_rpdo(now, true);  // disable voltage (or quick stop while it moves)
    (void)tx(make_nmt(NmtCommand::kEnterPreOperational, cfg_.node_id));
  }
  close_bus();
  char prefix[96];
  std::snprintf(prefix, sizeof prefix, "canopen_cia402 node %u on %s: ", cfg_.node_id,
                cfg_.interface.c_str());
  return Result::failure(prefix + why);
}

Result Cia402Drive::activate(TimeNs now) {
  if (!configured_) return Result::failure("canopen_cia402: activate() before configure()");
  close_bus();
  // Fresh state: nothing carried over from an earlier activation.
  health_ = BusHealth{};
  hb_consumer_ = HeartbeatConsumer(cfg_.node_id, cfg_.drive_heartbeat_timeout_ms * kMs);
  hb_producer_ = HeartbeatProducer(cfg_.master_node_id, cfg_.heartbeat_period_ms * kMs);
  sync_ = SyncProducer(cfg_.sync_period_ms * kMs);
  sdo_ = SdoClient(cfg_.node_id, cfg_.sdo_timeout_ms * kMs);
  fault_code_ = 0;
  needs_reactivation_ = false;
  emcy_active_ = false;
  last_emcy_ = 0;
  consecutive_send_failures_ = 0;
  bus_read_error_ = false;
  want_ = Want::kDisabled;
  was_enabled_ = false;
  reset_edge_pending_ = false;
  reset_window_until_ns_ = 0;
  target_force_n_ = 0.0;
  target_velocity_mps_ = 0.0;
  cw_sent_once_ = false;
  sent_cw_ = kCwDisableVoltage;
  drive_state_ = Cia402State::kUnknown;
  have_tpdo1_ = have_tpdo2_ = false;
  homing_ = DriveHoming::kIdle;  // a new activation: not referenced until homed
  homing_phase_ = HomingPhase::kIdle;

  const std::uint8_t n = cfg_.node_id;
  const std::uint16_t rx_ids[] = {
      static_cast<std::uint16_t>(kCobTpdo1 + n), static_cast<std::uint16_t>(kCobTpdo2 + n),
      static_cast<std::uint16_t>(kCobEmcy + n), static_cast<std::uint16_t>(kCobSdoTx + n),
      static_cast<std::uint16_t>(kCobHeartbeat + n)};
  try {
    bus_ = env_.open_bus(cfg_.interface, rx_ids);
    bus_ = with_can_log(std::move(bus_), cfg_.interface, cfg_.can_log, can_log_opened_);
  } catch (const std::exception& e) {
    return fail_activation(now, e.what());
  }

  StartupLink link(
      *bus_, env_.clock, now, [this](const CanFrame& f, TimeNs t) { on_frame(f, t); },
      [this](TimeNs t) { after_drain(t); });

  // 1. Pre-operational: PDOs stop, SDO works.
  if (tx(make_nmt(NmtCommand::kEnterPreOperational, n)) != TxStatus::kOk) {
    return fail_activation(link.now(), "cannot send NMT pre-operational");
  }

  // 2. Configuration by SDO.
  std::vector<SdoWrite> writes = {
      {kObjProducerHeartbeat, 0, cfg_.drive_heartbeat_period_ms, 2},
      {kObjConsumerHeartbeat, 1,
       (static_cast<std::uint32_t>(cfg_.master_node_id) << 16) | cfg_.drive_consumer_timeout_ms, 4},
      {kObjModeOfOperation, 0, static_cast<std::uint8_t>(cfg_.mode), 1},
      {kObjQuickStopOption, 0, static_cast<std::uint16_t>(cfg_.quick_stop_option), 2},
      {kObjAbortConnection, 0, static_cast<std::uint16_t>(cfg_.abort_connection_option), 2},
  };
  if (cfg_.quick_stop_decel_mps2 > 0.0) {
    writes.push_back(
        {kObjQuickStopDecel, 0, cfg_.scaling.decel_counts_per_s2(cfg_.quick_stop_decel_mps2), 4});
  }
  if (homing_configured_) {
    const DriveScaling& k = cfg_.scaling;
    writes.push_back({kObjHomingMethod, 0,
                      static_cast<std::uint8_t>(static_cast<std::int8_t>(homing_params_.method)),
                      1});
    writes.push_back({kObjHomingSpeeds, 1,
                      static_cast<std::uint32_t>(
                          std::abs(k.velocity_counts_per_s(homing_params_.switch_speed_mps))),
                      4});
    writes.push_back({kObjHomingSpeeds, 2,
                      static_cast<std::uint32_t>(
                          std::abs(k.velocity_counts_per_s(homing_params_.zero_speed_mps))),
                      4});
    writes.push_back(
        {kObjHomingAccel, 0, k.decel_counts_per_s2(homing_params_.acceleration_mps2), 4});
    writes.push_back({kObjHomeOffset, 0,
                      static_cast<std::uint32_t>(k.position_counts(homing_params_.home_offset_m)),
                      4});
  }
  if (cfg_.configure_pdos) {
    const std::uint32_t rpdo1 = kCobRpdo1 + n, tpdo1 = kCobTpdo1 + n, tpdo2 = kCobTpdo2 + n;
    const std::uint32_t target = cfg_.mode == kModeCst ? map_entry(kObjTargetTorque, 0, 16)
                                                       : map_entry(kObjTargetVelocity, 0, 32);
    const std::vector<SdoWrite> pdo = {
        {kRpdo1Comm, 1, kPdoInvalid | rpdo1, 4},
        {kRpdo1Map, 0, 0, 1},
        {kRpdo1Map, 1, map_entry(kObjControlword, 0, 16), 4},
        {kRpdo1Map, 2, target, 4},
        {kRpdo1Map, 0, 2, 1},
        {kRpdo1Comm, 2, kTransmissionEvent, 1},
        {kRpdo1Comm, 1, rpdo1, 4},
        {kTpdo1Comm, 1, kPdoInvalid | tpdo1, 4},
        {kTpdo1Map, 0, 0, 1},
        {kTpdo1Map, 1, map_entry(kObjPositionActual, 0, 32), 4},
        {kTpdo1Map, 2, map_entry(kObjVelocityActual, 0, 32), 4},
        {kTpdo1Map, 0, 2, 1},
        {kTpdo1Comm, 2, kTransmissionEvent, 1},
        {kTpdo1Comm, 5, cfg_.feedback_period_ms, 2},
        {kTpdo1Comm, 1, tpdo1, 4},
        {kTpdo2Comm, 1, kPdoInvalid | tpdo2, 4},
        {kTpdo2Map, 0, 0, 1},
        {kTpdo2Map, 1, map_entry(kObjStatusword, 0, 16), 4},
        {kTpdo2Map, 2, map_entry(kObjTorqueActual, 0, 16), 4},
        {kTpdo2Map, 0, 2, 1},
        {kTpdo2Comm, 2, kTransmissionEvent, 1},
        {kTpdo2Comm, 5, cfg_.feedback_period_ms, 2},
        {kTpdo2Comm, 1, tpdo2, 4},
    };
    writes.insert(writes.end(), pdo.begin(), pdo.end());
  }
  // RPDO1's receive timeout (CiA 301 deadline monitoring): the drive
  // performs 0x6007 when our commands stop. Armed by the first RPDO1 after
  // NMT start.
  writes.push_back({kRpdo1Comm, 5, cfg_.rpdo_timeout_ms, 2});
  for (const SdoWrite& w : writes) {
    const std::string err = link.download(sdo_, w.index, w.sub, w.value, w.size);
    if (!err.empty()) return fail_activation(link.now(), err);
    if (w.index == kObjProducerHeartbeat) {
      // The drive heartbeats from now on; our never-seen deadline starts here.
      hb_consumer_.start(link.now(), cfg_.drive_heartbeat_timeout_ms * kMs);
    }
    if (w.index == kObjConsumerHeartbeat) {
      // A CiA 301 consumer arms only on the first heartbeat after it was
      // configured: send one now, so that the drive watches us before it is
      // ever enabled (otherwise a daemon dying right after activate() would
      // go unnoticed by the drive).
      if (hb_producer_.send_now(link.now(), *bus_) != TxStatus::kOk) {
        return fail_activation(link.now(), "cannot send our heartbeat");
      }
    }
    if (fault_code_ != 0) return fail_activation(link.now(), fault_text(fault_code_));
  }
  std::uint32_t display = 0;
  if (const std::string err = link.upload(sdo_, kObjModeDisplay, 0, display); !err.empty()) {
    return fail_activation(link.now(), err);
  }
  if (static_cast<std::int8_t>(display & 0xFF) != cfg_.mode) {
    return fail_activation(
        link.now(), "mode of operation display 0x6061 = " +
                        std::to_string(static_cast<std::int8_t>(display & 0xFF)) + ", expected " +
                        std::to_string(cfg_.mode));
  }

  // 3. NMT start; wait for an operational heartbeat and both TPDOs.
  if (tx(make_nmt(NmtCommand::kStart, n)) != TxStatus::kOk) {
    return fail_activation(link.now(), "cannot send NMT start");
  }
  const TimeNs start_timeout =
      std::max<TimeNs>(cfg_.enable_timeout_ms, cfg_.drive_heartbeat_timeout_ms) * kMs;
  const bool started = link.run_until(start_timeout, [this](TimeNs t) {
    if (fault_code_ != 0) return true;
    const bool operational = hb_consumer_.last_state() == NmtState::kOperational &&
                             hb_consumer_.status(t) == HeartbeatConsumer::Status::kAlive;
    return operational && have_tpdo1_ && have_tpdo2_;
  });
  if (fault_code_ != 0) return fail_activation(link.now(), fault_text(fault_code_));
  if (!started) {
    char why[160];
    std::snprintf(why, sizeof why,
                  "not operational after NMT start (heartbeat %s, state %s, TPDO1 %s, TPDO2 %s)",
                  to_string(hb_consumer_.status(link.now())),
                  hb_consumer_.last_state() ? to_string(*hb_consumer_.last_state()) : "none",
                  have_tpdo1_ ? "seen" : "missing", have_tpdo2_ ? "seen" : "missing");
    return fail_activation(link.now(), why);
  }

  // 4. Walk to Operation enabled.
  active_ = true;
  want_ = Want::kEnabled;
  enable_deadline_ns_ = link.now() + cfg_.enable_timeout_ms * kMs;
  send_rpdo(link.now(), true);
  link.run_until(cfg_.enable_timeout_ms * kMs + 50 * kMs, [this](TimeNs) {
    return fault_code_ != 0 || (drive_state_ == Cia402State::kOperationEnabled && was_enabled_);
  });
  if (fault_code_ != 0 || drive_state_ != Cia402State::kOperationEnabled) {
    const std::string why =
        std::string(fault_code_ ? fault_text(fault_code_) : "enable walk did not finish") +
        " (drive state: " + to_string(drive_state_) + ")";
    return fail_activation(link.now(), why);
  }
  return Result::success();
}

void Cia402Drive::deactivate(TimeNs now) {
  if (!bus_) {
    active_ = false;
    return;
  }
  want_ = Want::kDisabled;
  reset_edge_pending_ = false;
  StartupLink link(
      *bus_, env_.clock, now, [this](const CanFrame& f, TimeNs t) { on_frame(f, t); },
      [this](TimeNs t) {
        produce(t);
        send_rpdo(t, false);
      });
  send_rpdo(now, true);
  link.run_until(200 * kMs, [this](TimeNs) {
    return drive_state_ != Cia402State::kOperationEnabled &&
           drive_state_ != Cia402State::kQuickStopActive;
  });
  // Disable voltage explicitly even after a quick stop, then stop the PDOs and
  // switch off the drive's watch on our heartbeat (we stop producing it).
  want_ = Want::kDisabled;
  if (fault_code_ == 0) send_rpdo(link.now(), true);
  active_ = false;
  (void)tx(make_nmt(NmtCommand::kEnterPreOperational, cfg_.node_id));
  (void)link.download(sdo_, kObjConsumerHeartbeat, 1, 0, 4);
  close_bus();
}

// ---------------------------------------------------------------- RT calls

void Cia402Drive::enable(TimeNs now) {
  service(now);
  if (!active_ || fault_code_ != 0) {
    ++counters_.ignored_commands;  // a fault needs fault_reset() first
    return;
  }
  if (want_ != Want::kEnabled) {
    want_ = Want::kEnabled;
    was_enabled_ = false;
    enable_deadline_ns_ = now + cfg_.enable_timeout_ms * kMs;
    target_force_n_ = 0.0;
    target_velocity_mps_ = 0.0;
  }
  send_rpdo(now, true);
}

void Cia402Drive::disable(TimeNs now) {
  service(now);
  if (homing_phase_ != HomingPhase::kIdle && homing_phase_ != HomingPhase::kRecover) {
    homing_fail(kFaultHomingAborted);
  }
  want_ = Want::kDisabled;
  was_enabled_ = false;
  send_rpdo(now, true);
}

void Cia402Drive::quick_stop(TimeNs now) {
  service(now);
  if (homing_phase_ != HomingPhase::kIdle && homing_phase_ != HomingPhase::kRecover) {
    homing_fail(kFaultHomingAborted);
  }
  want_ = Want::kQuickStop;
  was_enabled_ = false;
  send_rpdo(now, true);
}

void Cia402Drive::fault_reset(TimeNs now) {
  service(now);
  if (!active_ || needs_reactivation_) {
    ++counters_.ignored_commands;  // bus restart or reboot: deactivate + activate
    return;
  }
  emcy_active_ = false;  // the operator acknowledges it; a drive still in fault keeps the latch
  want_ = Want::kDisabled;
  reset_edge_pending_ = true;
  reset_window_until_ns_ = now + cfg_.enable_timeout_ms * kMs;
  send_rpdo(now, true);
  if (reset_edge_pending_) send_rpdo(now, true);  // first word had bit 7 high: now the edge
}

void Cia402Drive::command_force(TimeNs now, double force_n) {
  if (homing_phase_ != HomingPhase::kIdle) {
    // The drive moves by itself while homing; the command still feeds its RPDO timeout.
    ++counters_.ignored_commands;
    service(now);
    send_rpdo(now, true);
    return;
  }
  if (!std::isfinite(force_n)) force_n = 0.0;
  if (cfg_.mode == kModeCst) {
    target_force_n_ = force_n;
  } else {
    // CSV: integrate a = F / m into the velocity reference.
    const double dt =
        last_force_ns_ > 0 ? std::clamp(to_seconds(now - last_force_ns_), 0.0, 0.2) : 0.0;
    target_velocity_mps_ = std::clamp(target_velocity_mps_ + force_n / cfg_.csv_mass_kg * dt,
                                      -cfg_.max_velocity_mps, cfg_.max_velocity_mps);
  }
  last_force_ns_ = now;
  service(now);
  send_rpdo(now, true);
}

void Cia402Drive::command_velocity(TimeNs now, double velocity_mps) {
  if (cfg_.mode != kModeCsv) {
    ++counters_.ignored_commands;  // a torque drive has no velocity reference
    service(now);
    return;
  }
  if (homing_phase_ != HomingPhase::kIdle) {
    ++counters_.ignored_commands;
    service(now);
    send_rpdo(now, true);
    return;
  }
  if (!std::isfinite(velocity_mps)) velocity_mps = 0.0;
  target_velocity_mps_ = std::clamp(velocity_mps, -cfg_.max_velocity_mps, cfg_.max_velocity_mps);
  service(now);
  send_rpdo(now, true);
}

DriveFeedback Cia402Drive::read(TimeNs now) {
  service(now);
  // At least one RPDO1 per cycle while the drive is not driven (disabled,
  // quick stop, fault, the enable walk), so that its receive timeout watches
  // the control thread itself and not whether the loop commands. read() is
  // the first call of a cycle: a cycle that sent nothing is made up here.
  // While the drive is enabled and driven, only command_force() /
  // command_velocity() feed it: a loop that stops commanding an enabled
  // drive is stopped by the drive, as the sim drive's command_timeout_s does.
  const bool driven =
      fault_code_ == 0 && want_ == Want::kEnabled && drive_state_ == Cia402State::kOperationEnabled;
  if (active_ && bus_ && !rpdo_since_read_ && !driven) {
    send_rpdo(now, true);
    ++counters_.keepalive_rpdo_sent;
  }
  rpdo_since_read_ = false;
  DriveFeedback fb;
  fb.header.stamp_ns = tpdo1_ns_;
  fb.header.sequence = sequence_;
  const TimeNs stale = cfg_.feedback_stale_ms * kMs;
  fb.header.valid = bus_ && active_ && have_tpdo1_ && have_tpdo2_ && now - tpdo1_ns_ <= stale &&
                    now - tpdo2_ns_ <= stale && !health_.bus_off();
  fb.position_m = cfg_.scaling.position_m(position_counts_);
  fb.velocity_mps = cfg_.scaling.velocity_mps(velocity_counts_);
  fb.force_n = cfg_.scaling.force_n(torque_permille_);
  fb.fault_code = fault_code_;
  fb.homing = homing_;
  if (fault_code_ != 0) {
    fb.state = DriveState::kFault;
  } else {
    switch (drive_state_) {
      case Cia402State::kOperationEnabled:
        fb.state = DriveState::kEnabled;
        break;
      case Cia402State::kQuickStopActive:
        fb.state = DriveState::kQuickStop;
        break;
      case Cia402State::kFault:
      case Cia402State::kFaultReactionActive:
        fb.state = DriveState::kFault;
        break;
      default:
        fb.state = want_ == Want::kEnabled ? DriveState::kEnabling : DriveState::kDisabled;
    }
  }
  return fb;
}

}  // namespace craned::drivers::canopen
