// Simulated CiA 402 servo drive (CST and CSV) for crane-drive-sim and tests.
// The caller couples it to the plant: set_feedback() with the trolley state,
// trolley_force_n() for the force the motor puts on the trolley.
//
// Quick stop (quick stop active, and fault reaction active) is a ramp: the
// velocity setpoint runs from the velocity at the start to 0 at the quick
// stop deceleration 0x6085 (counts/s^2, written by the master or the
// configured default), tracked by the velocity loop plus a feed-forward
// force ramp_feedforward_kg * deceleration. With 0x605A = 1..3 the drive is
// switch on disabled once at rest (the holding brake), with 5..7 it holds.
//
// Communication supervision, as a drive configured by craned: the heartbeat
// consumer 0x1016 (EMCY 0x8130 when the master's heartbeat stops) and the
// RPDO1 receive timeout 0x1400 sub 5 (EMCY 0x8250 when the commands stop).
// Either performs the abort connection option 0x6007: 0 nothing, 1 fault
// (fault reaction = the quick-stop ramp, then Fault), 2 disable voltage,
// 3 quick stop (ramp, then as 0x605A says). The communication error is
// latched (error register 0x1001 bit 4, statusword bit 7 "warning"): the
// drive does not leave switch on disabled until the master sends a fault
// reset edge (controlword bit 7) with the cause gone (RPDOs arriving, the
// heartbeat back); then it sends the EMCY error reset 0x0000.
//
// Homing mode 6 (0x6060 = 6; mode switches are accepted in Operation
// enabled, as CiA 402 allows): the rising edge of controlword bit 4 starts
// the method of 0x6098. 35 and 37 (home on the current position): attained
// at once. Any other method: the velocity loop runs at 0x6099:1 towards
// home_switch_m (the plant's x of the reference switch); where the trolley
// passes it the position becomes the home offset 0x607C (position actual
// = x - switch + offset, counts), then it stops and reports attained. No
// home_switch_m, method 0, or an injected homing error: statusword bit 13.
// Statusword in mode 6: bit 12 attained, bit 13 error, bit 10 target
// reached (stopped: attained, error, or not started). A boot-up loses the
// reference (position actual counts from where the trolley stands).
#pragma once

#include <optional>
#include <string>

#include "craned/drivers/canopen/cia402.hpp"
#include "craned/drivers/canopen/sim/object_dictionary.hpp"

namespace craned::drivers::canopen::sim {

enum class DriveFault : std::uint8_t {
  kNone,
  kEmcy,           ///< EMCY 0x2310 (overcurrent) and the Fault state
  kFaultState,     ///< Fault state without an EMCY
  kLostHeartbeat,  ///< stops its heartbeat, the rest goes on
  kSilence,        ///< stops sending anything (still receives)
  kBusOff,         ///< writes a bus-off error frame, then neither sends nor receives
  kHomingError,    ///< the running (or next) homing ends with statusword bit 13
};

const char* to_string(DriveFault f);
/// "emcy", "fault-state", "lost-heartbeat", "silence", "bus-off"; nullopt otherwise.
std::optional<DriveFault> parse_drive_fault(const std::string& s);

struct SimDriveConfig {
  std::uint8_t node = 1;
  DriveScaling scaling;
  double max_force_n = 50.0;               ///< CSV loop and quick-stop limit
  double velocity_gain_n_per_mps = 200.0;  ///< CSV: F = k (v_ref - v)
  double brake_gain_n_per_mps = 100.0;     ///< disabled: the holding brake
  double quick_stop_decel_mps2 = 0.3;      ///< 0x6085 until the master writes it
  double ramp_feedforward_kg = 0.0;        ///< quick-stop ramp feed-forward mass (0: none)
  std::optional<double> home_switch_m;     ///< the reference switch's x (homing methods != 35/37)
  double position_zero_m = 0.0;            ///< position actual = x - this until homed
};

class SimCia402Drive final : public SimNode {
 public:
  SimCia402Drive(CanBus& bus, const SimDriveConfig& config);

  /// Trolley state from the plant (m, m/s).
  void set_feedback(double position_m, double velocity_mps, TimeNs now);
  /// The force the drive puts on the trolley now, N.
  double trolley_force_n() const { return force_n_; }
  void inject(DriveFault fault, TimeNs now);
  /// Ends silence / deafness / lost heartbeat (drive faults need a fault reset).
  void clear_comm_faults(TimeNs now);

  Cia402State state() const { return state_; }
  std::int8_t mode() const { return static_cast<std::int8_t>(od_.get(kObjModeDisplay, 0)); }
  std::uint16_t controlword() const {
    return static_cast<std::uint16_t>(od_.get(kObjControlword, 0));
  }
  std::uint64_t fault_resets() const { return fault_resets_; }
  /// The latched communication error (0x8130, 0x8250), 0 = none.
  std::uint16_t comm_error() const { return comm_error_; }
  /// The quick-stop deceleration 0x6085 in m/s^2.
  double quick_stop_decel_mps2() const;
  /// The quick-stop ramp's present velocity setpoint, m/s.
  double ramp_velocity_mps() const { return ramp_v_mps_; }
  bool homing_attained() const { return homing_attained_; }
  bool homing_running() const { return homing_running_; }

 private:
  void on_nmt_change(NmtState from, NmtState to, TimeNs now) override;
  void on_rpdo(int n, TimeNs now) override;
  void on_consumer_timeout(std::uint8_t producer, TimeNs now) override;
  void on_rpdo_timeout(int n, TimeNs now) override;
  /// A lost heartbeat or RPDO: EMCY `code`, latch, the 0x6007 action.
  void communication_abort(std::uint16_t code, TimeNs now);
  void publish_statusword();
  void on_step(TimeNs now) override;
  std::uint32_t check_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value) override;
  void on_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, TimeNs now) override;
  void set_state(Cia402State s, TimeNs now);
  void apply_controlword(std::uint16_t cw, TimeNs now);
  void enter_fault(std::uint16_t emcy_code, TimeNs now);
  void update_force();
  void homing_step(TimeNs now);

  SimDriveConfig cfg_;
  Cia402State state_ = Cia402State::kNotReadyToSwitchOn;
  std::uint16_t last_cw_ = 0;
  bool emcy_fault_ = false;
  double velocity_mps_ = 0.0;
  double force_n_ = 0.0;
  double ramp_v_mps_ = 0.0;
  TimeNs last_step_ns_ = 0;
  bool stepped_ = false;
  std::uint16_t comm_error_ = 0;
  std::uint64_t fault_resets_ = 0;
  double position_m_ = 0.0;
  double zero_m_ = 0.0;
  bool homing_running_ = false;
  bool homing_stopping_ = false;
  bool homing_attained_ = false;
  bool homing_error_ = false;
  bool homing_error_injected_ = false;
  double homing_v_ref_mps_ = 0.0;
};

}  // namespace craned::drivers::canopen::sim
