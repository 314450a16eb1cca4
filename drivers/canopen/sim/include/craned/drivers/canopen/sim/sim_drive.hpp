// Simulated CiA 402 servo drive (CST and CSV) for crane-drive-sim and tests.
// The caller couples it to the plant: set_feedback() with the trolley state,
// trolley_force_n() for the force the motor puts on the trolley.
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

 private:
  void on_nmt_change(NmtState from, NmtState to, TimeNs now) override;
  void on_rpdo(int n, TimeNs now) override;
  void on_consumer_timeout(std::uint8_t producer, TimeNs now) override;
  void on_step(TimeNs now) override;
  std::uint32_t check_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value) override;
  void on_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, TimeNs now) override;
  void set_state(Cia402State s, TimeNs now);
  void apply_controlword(std::uint16_t cw, TimeNs now);
  void enter_fault(std::uint16_t emcy_code, TimeNs now);
  void update_force();

  SimDriveConfig cfg_;
  Cia402State state_ = Cia402State::kNotReadyToSwitchOn;
  std::uint16_t last_cw_ = 0;
  bool emcy_fault_ = false;
  double velocity_mps_ = 0.0;
  double force_n_ = 0.0;
  std::uint64_t fault_resets_ = 0;
};

}  // namespace craned::drivers::canopen::sim
