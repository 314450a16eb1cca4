// Driver interfaces: the swing-angle encoder, the range scanner and the
// trolley drive. Every driver has the same lifecycle, with a physical meaning:
//
//   UNCONFIGURED --configure()--> INACTIVE --activate()--> ACTIVE
//        ACTIVE --deactivate()--> INACTIVE
//
//   INACTIVE: parameters are checked, nothing moves, the drive is not enabled.
//   ACTIVE:   the device is talking to us; for the drive, power is on and the
//             trolley follows commands.
//
// configure(), activate() and deactivate() run on the start-up/shut-down
// thread (they may block, allocate and log). Everything marked "RT" runs in
// the 20 Hz real-time cycle: fast, no allocation, no blocking, no logging.
// Time always comes from the caller. Any error path of a drive ends with the
// drive not enabled; deactivate() never fails and always disables.
#pragma once

#include <memory>
#include <string>

#include "craned/drivers/parameters.hpp"
#include "craned/drivers/types.hpp"

namespace craned::drivers {

/// Result of a lifecycle call. ok == false carries a message for the operator.
struct Result {
  bool ok = true;
  std::string message;
  static Result success() { return {}; }
  static Result failure(std::string why) { return {false, std::move(why)}; }
};

class Driver {
 public:
  virtual ~Driver() = default;
  /// Reads and validates the driver's own parameters (strictly: unknown keys
  /// are errors), usually with read_parameters() (parameter_reader.hpp).
  /// Throws config::ConfigError naming the file, line, key and value.
  virtual void configure(const DriverParameters& params) = 0;
  virtual Result activate(TimeNs now) = 0;
  virtual void deactivate(TimeNs now) = 0;
};

class SwingAngleSensor : public Driver {
 public:
  /// RT. The newest sample available at `now` (the same one again when nothing
  /// new arrived: its sequence tells).
  virtual SwingSample read(TimeNs now) = 0;
};

class RangeScanner : public Driver {
 public:
  /// RT. Copies the newest complete scan into `out` (header.sequence tells
  /// whether it is new). Returns false when there is no scan at all yet.
  virtual bool read(TimeNs now, RangeScan& out) = 0;
};

class TrolleyDrive : public Driver {
 public:
  /// After activate() the drive is enabled (activate fails otherwise).
  /// RT from here on: every call is a non-blocking request; its effect shows
  /// in read().state over the following cycles.
  virtual void enable(TimeNs now) = 0;
  virtual void disable(TimeNs now) = 0;
  /// Stop on the drive's own quick-stop ramp, then hold disabled/quick-stop.
  virtual void quick_stop(TimeNs now) = 0;
  /// Acknowledge a fault (only ever on an operator's command).
  virtual void fault_reset(TimeNs now) = 0;
  /// Force on the trolley, N (converted to torque at the driver boundary).
  virtual void command_force(TimeNs now, double force_n) = 0;
  /// Velocity of the trolley, m/s, for drives run in a velocity mode.
  virtual void command_velocity(TimeNs now, double velocity_mps) = 0;
  /// RT. Newest feedback.
  virtual DriveFeedback read(TimeNs now) = 0;

  /// Homing (craned.yaml homing.method: drive). Start-up thread, before
  /// activate(): the procedure the drive runs on start_homing(). A drive
  /// without a homing procedure keeps this default and says so.
  virtual Result configure_homing(const HomingParameters& homing) {
    (void)homing;
    return Result::failure("this trolley drive has no homing procedure");
  }
  /// RT, non-blocking. Starts the configured procedure on an enabled drive
  /// at rest; false when it cannot start now (not enabled, faulted, not
  /// configured, already running). Progress and result in read().homing;
  /// the drive moves by itself until it ends (force / velocity commands are
  /// ignored meanwhile); quick_stop() or disable() abort it (kError).
  virtual bool start_homing(TimeNs now) {
    (void)now;
    return false;
  }
};

}  // namespace craned::drivers
