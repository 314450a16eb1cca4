// canopen_cia402: the trolley drive as a CiA 402 servo on CANopen.
//
// activate() (start-up thread, blocking): NMT pre-operational, configure by
// SDO (heartbeats 0x1017/0x1016, mode 0x6060 checked against 0x6061, quick
// stop option 0x605A, abort connection option 0x6007, quick-stop
// deceleration 0x6085 when configured, PDO mapping, the RPDO1 receive
// timeout 0x1400 sub 5), NMT start, then walk the state machine to
// Operation enabled within enable_timeout_ms. Any failure sends disable
// voltage and closes the bus.
//
// RT calls (read, command_*, enable, ...) never block: they drain the bus,
// produce our heartbeat (and SYNC when configured), check the drive's
// heartbeat and the age of its TPDOs, and send RPDO1 (controlword + target).
//
// The drive stops by itself when craned stalls or dies (stall_timeout.hpp):
// both signs of life it watches come from the CONTROL thread, i.e. from the
// loop's calls into this driver (there is no heartbeat thread): RPDO1
// against rpdo_timeout_ms (sent by every command; while the drive is not
// driven, read() sends it when the previous cycle sent none; while it is
// enabled, only commands count: a loop that stops commanding an enabled
// drive is stopped by the drive), and our heartbeat (heartbeat_period_ms, sent on
// the first call at least that long after the previous one) against the
// drive's consumer 0x1016 (drive_consumer_timeout_ms). Either timeout makes
// the drive perform abort_connection_option 0x6007 (quick stop by default)
// and send an EMCY (0x8250 RPDO timeout, 0x8130 heartbeat), which this
// driver latches as its fault_code when it hears it. During the blocking
// activate()/deactivate() the start-up thread produces both; between
// activate() and the first cycle nobody does, so the loop must start within
// rpdo_timeout_ms of activate() returning.
//
// PDOs: RPDO1 = controlword (16) + target torque 0x6071 (16, CST) or target
// velocity 0x60FF (32, CSV); TPDO1 = position actual (32) + velocity actual
// (32), sampled together; TPDO2 = statusword (16) + torque actual (16).
// TPDOs are event-timed. read()'s stamp is TPDO1's receive time, the time of
// the frame that carried both the position and the velocity.
//
// Faults (EMCY, drive fault state, heartbeat lost or never seen, stale
// TPDO, bus-off, bus restart, failed sends, the drive leaving Operation
// enabled by itself, a drive reboot) latch DriveState::kFault with a
// fault_code (below) and command quick stop / disable voltage while the bus
// works. Only fault_reset() clears the latch, and only once the cause is gone.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/canopen/bus_factory.hpp"
#include "craned/drivers/canopen/can_log.hpp"
#include "craned/drivers/canopen/cia402.hpp"
#include "craned/drivers/canopen/emcy.hpp"
#include "craned/drivers/canopen/error_frame.hpp"
#include "craned/drivers/canopen/nmt.hpp"
#include "craned/drivers/canopen/sdo.hpp"
#include "craned/drivers/driver.hpp"

namespace craned::drivers::canopen {

/// fault_code values. An EMCY sets its own code (0x0001..0xFFFF); local
/// detections use 0x0001xxxx.
inline constexpr std::uint32_t kFaultDriveFaultState = 0x00010001;  ///< statusword fault, no EMCY
inline constexpr std::uint32_t kFaultHeartbeatLost = 0x00010002;
inline constexpr std::uint32_t kFaultHeartbeatNeverSeen = 0x00010003;
inline constexpr std::uint32_t kFaultFeedbackStale = 0x00010004;
inline constexpr std::uint32_t kFaultBusOff = 0x00010005;
inline constexpr std::uint32_t kFaultBusRestarted = 0x00010006;
inline constexpr std::uint32_t kFaultSendFailed = 0x00010007;
inline constexpr std::uint32_t kFaultBusReadError = 0x00010008;
inline constexpr std::uint32_t kFaultEnableTimeout = 0x00010009;
inline constexpr std::uint32_t kFaultLeftOperation =
    0x0001000A;  ///< dropped out of Operation enabled
inline constexpr std::uint32_t kFaultNodeNotOperational = 0x0001000B;
inline constexpr std::uint32_t kFaultDriveRebooted = 0x0001000C;  ///< boot-up seen: re-activate
inline constexpr std::uint32_t kFaultHomingError = 0x0001000D;    ///< statusword bit 13
inline constexpr std::uint32_t kFaultHomingTimeout = 0x0001000E;  ///< homing.timeout_s passed
inline constexpr std::uint32_t kFaultHomingMode = 0x0001000F;     ///< 0x6060 switch failed
inline constexpr std::uint32_t kFaultHomingAborted = 0x00010010;  ///< stopped during homing
// The drive's own EMCY codes for a stalled master (they are its fault_code as sent):
//   0x8130 (kEmcyHeartbeat): our heartbeat stopped for drive_consumer_timeout_ms
//   0x8250 (kEmcyRpdoTimeout): no RPDO1 for rpdo_timeout_ms

const char* fault_text(std::uint32_t fault_code);

struct Cia402Config {
  std::string interface = "can0";
  /// candump -l file of every frame this driver receives and sends ("" none).
  std::string can_log;
  std::uint8_t node_id = 1;
  std::uint8_t master_node_id = 127;  ///< our heartbeat is 0x700 + this
  std::int8_t mode = kModeCst;
  DriveScaling scaling;
  std::int16_t max_torque_permille = 1000;         ///< CST command limit
  double max_velocity_mps = 1.0;                   ///< CSV command limit
  double csv_mass_kg = 0.0;                        ///< CSV: command_force integrates F / m
  std::int16_t quick_stop_option = 2;              ///< 0x605A
  std::int16_t abort_connection_option = 3;        ///< 0x6007: 1 fault, 2 disable, 3 quick stop
  double quick_stop_decel_mps2 = 0.0;              ///< 0x6085 when > 0; 0: the drive's own
  std::uint16_t rpdo_timeout_ms = 150;             ///< 0x1400 sub 5 on the drive
  std::uint16_t heartbeat_period_ms = 100;         ///< ours
  std::uint16_t drive_consumer_timeout_ms = 350;   ///< 0x1016: the drive's timeout on ours
  std::uint16_t drive_heartbeat_period_ms = 100;   ///< 0x1017
  std::uint16_t drive_heartbeat_timeout_ms = 350;  ///< our timeout on the drive's
  std::uint16_t feedback_period_ms = 10;           ///< TPDO event timer
  std::uint16_t feedback_stale_ms = 150;           ///< older feedback is a fault
  std::uint16_t sync_period_ms = 0;                ///< 0: no SYNC
  std::uint16_t sdo_timeout_ms = 100;
  std::uint16_t enable_timeout_ms = 1000;
  bool configure_pdos = true;
};

/// Reads the driver's parameters (strict). Throws config::ConfigError.
/// `loop_period_s` is the control loop's period: the stall timeouts are
/// checked against it (stall_timeout.hpp) and rpdo_timeout_ms defaults to 3 of it.
Cia402Config read_cia402_config(config::MapReader& params, double loop_period_s);
/// Empty when `c` fits a loop of `loop_period_s`, else the offending key and why.
struct TimeoutProblem {
  std::string key;
  std::string why;
};
std::optional<TimeoutProblem> check_cia402_timeouts(const Cia402Config& c, double loop_period_s);

/// Counters for diagnostics (monotonic).
struct Cia402Counters {
  std::uint64_t malformed_frames = 0;   ///< wrong length, RTR, extended, bad content
  std::uint64_t unexpected_frames = 0;  ///< a COB-ID we did not ask for
  std::uint64_t emcy_received = 0;
  std::uint64_t tpdo1_received = 0;
  std::uint64_t tpdo2_received = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t ignored_commands = 0;  ///< enable while faulted, velocity in CST, ...
  std::uint64_t rpdo_sent = 0;
  std::uint64_t keepalive_rpdo_sent = 0;  ///< sent by read() because the cycle before sent none
};

class Cia402Drive final : public TrolleyDrive {
 public:
  explicit Cia402Drive(DriverEnvironment env);
  ~Cia402Drive() override;

  void configure(const DriverParameters& params) override;
  void configure(const Cia402Config& config);
  Result activate(TimeNs now) override;
  void deactivate(TimeNs now) override;

  void enable(TimeNs now) override;
  void disable(TimeNs now) override;
  void quick_stop(TimeNs now) override;
  void fault_reset(TimeNs now) override;
  void command_force(TimeNs now, double force_n) override;
  void command_velocity(TimeNs now, double velocity_mps) override;
  DriveFeedback read(TimeNs now) override;
  /// Writes 0x6098, 0x6099:1/2, 0x609A and 0x607C at the next activate().
  Result configure_homing(const HomingParameters& homing) override;
  /// RT. Homing mode by SDO (0x6060 = 6, checked on 0x6061), controlword
  /// bit 4 rising, statusword bits 12 + 10 (attained) or 13 (error), then
  /// the cyclic mode back by SDO (checked), all stepped by the RT calls.
  bool start_homing(TimeNs now) override;
  DriveHoming homing() const { return homing_; }

  const Cia402Config& config() const { return cfg_; }
  const Cia402Counters& counters() const { return counters_; }
  const BusHealth& bus_health() const { return health_; }
  /// The can_log's counters while the bus is open with a log; nullopt otherwise.
  std::optional<CanLogCounters> can_log_counters() const {
    const auto* log = dynamic_cast<const LoggedCanBus*>(bus_.get());
    return log ? std::optional<CanLogCounters>(log->log_counters()) : std::nullopt;
  }
  /// The last controlword sent (for tests and diagnostics).
  std::uint16_t last_controlword() const { return sent_cw_; }
  Cia402State drive_state() const { return drive_state_; }
  std::uint32_t last_emcy_code() const { return last_emcy_; }

 private:
  enum class Want : std::uint8_t { kDisabled, kEnabled, kQuickStop };
  void on_frame(const CanFrame& f, TimeNs now);
  void service(TimeNs now);      // drain + after_drain
  void after_drain(TimeNs now);  // produce, supervise, send a changed controlword
  void drain(TimeNs now);
  void produce(TimeNs now);  // our heartbeat and SYNC
  void supervise(TimeNs now);
  void latch(std::uint32_t code);
  TxStatus tx(const CanFrame& f);
  std::uint16_t choose_controlword() const;
  /// Sends RPDO1; unless `always`, only when the controlword changed.
  void send_rpdo(TimeNs now, bool always);
  std::uint32_t current_cause(TimeNs now) const;  // what would fault now (0: none)
  Result fail_activation(TimeNs now, const std::string& why);
  void homing_step(TimeNs now);
  void homing_fail(std::uint32_t code);
  void close_bus();

  DriverEnvironment env_;
  Cia402Config cfg_;
  bool configured_ = false;
  std::unique_ptr<CanBus> bus_;
  bool can_log_opened_ = false;  // the first activate truncates, later ones append
  bool active_ = false;

  HeartbeatProducer hb_producer_{127, 0};
  SyncProducer sync_{0};
  HeartbeatConsumer hb_consumer_;
  SdoClient sdo_;
  BusHealth health_;
  Cia402Counters counters_;

  // Supervision
  std::uint32_t fault_code_ = 0;      // latched; 0 = none
  bool needs_reactivation_ = false;   // bus restart or drive reboot: fault_reset cannot clear
  TimeNs reset_window_until_ns_ = 0;  // fault_reset() clears the latch until then
  bool emcy_active_ = false;
  std::uint32_t last_emcy_ = 0;
  int consecutive_send_failures_ = 0;
  bool bus_read_error_ = false;

  // Commands
  Want want_ = Want::kDisabled;
  TimeNs enable_deadline_ns_ = 0;
  bool reset_edge_pending_ = false;  // send bit 7 high once
  bool was_enabled_ = false;         // we reached Operation enabled since enable()
  double target_force_n_ = 0.0;
  double target_velocity_mps_ = 0.0;
  TimeNs last_force_ns_ = 0;
  std::uint16_t sent_cw_ = kCwDisableVoltage;
  bool cw_sent_once_ = false;

  // Feedback
  Cia402State drive_state_ = Cia402State::kUnknown;
  std::uint16_t statusword_ = 0;
  TimeNs tpdo1_ns_ = 0;
  TimeNs tpdo2_ns_ = 0;
  bool have_tpdo1_ = false;
  bool have_tpdo2_ = false;
  std::int32_t velocity_counts_ = 0;
  std::int16_t torque_permille_ = 0;
  std::int32_t position_counts_ = 0;
  std::uint32_t sequence_ = 0;
  bool rpdo_since_read_ = false;  // an RPDO went out since the last read()

  // Homing (all RT, stepped by service()).
  enum class HomingPhase : std::uint8_t {
    kIdle,
    kSetMode,       // 0x6060 = 6 sent
    kCheckMode,     // 0x6061 read
    kRunning,       // controlword bit 4 high; watching the statusword
    kRestoreMode,   // 0x6060 = the cyclic mode sent
    kCheckRestore,  // 0x6061 read
    kRecover,       // after a failure: the cyclic mode back (best effort)
  };
  bool homing_configured_ = false;
  HomingParameters homing_params_;
  DriveHoming homing_ = DriveHoming::kIdle;
  HomingPhase homing_phase_ = HomingPhase::kIdle;
  bool homing_recover_sent_ = false;
  TimeNs homing_deadline_ns_ = 0;
  std::uint64_t homing_tpdo2_mark_ = 0;  // TPDO2 count when bit 4 went high
};

}  // namespace craned::drivers::canopen
