// Simulated trolley drive (driver type "sim", kind "trolley_drive"). Drives
// the SimWorld's power stage (Actuator) and reports the trolley's position and
// velocity. State machine (DriveState):
//
//   kDisabled --enable()--> kEnabling --enable_delay_s--> kEnabled
//   kEnabled  --disable()--> kDisabled            (force 0: the trolley coasts)
//   kEnabled  --quick_stop()--> kQuickStop --stopped--> kDisabled
//             (the velocity setpoint ramps from the present velocity to 0 at
//              quick_stop_decel_mps2; "stopped": setpoint 0 and
//              |v| <= stop_velocity_mps. Like CiA 402 quick-stop option 2.
//              With quick_stop_hold: true (option 6) the drive stays in
//              kQuickStop holding the trolley at rest, so a swinging payload
//              cannot pull it away, until disable(). Commands and enable() are
//              ignored during a quick stop.)
//   kEnabled  --no command for command_timeout_s--> kQuickStop (fault_code
//             0x8250), holding at rest after the ramp --fault_reset()--> kDisabled
//             (the drive's own stall rule: see "Command timeout" below)
//   any       --fault (injected, overspeed, non-finite command)--> kFault (force 0)
//   kFault    --fault_reset()--> kDisabled        (then enable() again)
//
// activate() enables at once (kEnabled). The drive runs in one mode, set by
// configuration (by default crane.drive.mode): in "force" mode
// command_force() sets the force (clipped to force_limit_n) and
// command_velocity() is rejected (counted); in "velocity" mode the other way
// round: a speed-controlled inverter (CiA 402 CSV) whose speed loop tracks
// the setpoint at every world tick as craned::speed_loop_acceleration does
// (first-order lag speed_lag_s, acceleration limit accel_limit_mps2, jerk
// limit jerk_limit_mps3), the force it needs within force_limit_n: the same
// drive as the offline tools' DrivenPlant.
// Commands are ignored unless kEnabled. Every error path ends with the power
// stage off.
//
// Command timeout (craned/drivers/stall_timeout.hpp). While kEnabled, every
// accepted command_force() / command_velocity() (the drive's mode, finite)
// re-arms a deadline `command_timeout_s` ahead; becoming kEnabled arms it
// too. When it passes, the power stage switches to the quick-stop ramp at
// the world tick where the deadline falls, even when that tick lies inside
// one long advance of the world (a caller that stalled and then calls again:
// the world integrates the gap tick by tick and the ramp begins where it
// should, not at the late call). This is CiA 402's abort connection option
// 0x6007 = quick stop on an RPDO timeout: state kQuickStop with fault_code
// 0x8250 (the CiA 301 EMCY code "RPDO timeout"), the ramp, then holding the
// trolley at rest, whatever quick_stop_hold says (CiA 402 quick-stop option
// 6: the simulated crane has no holding brake, and a trolley left coasting
// would be pushed on by its swinging payload). Latched: commands and
// enable() do not leave it; disable() switches the power off and keeps the
// fault (kFault, 0x8250); fault_reset() once at rest (or in kFault), then
// enable(), do.
//
// Feedback sample k is taken at epoch + k * feedback_period_s (sequence k + 1,
// stamped with that time) and readable feedback_latency_s later; force_n is
// the force the power stage applied. A commanded force acts command_delay_s
// after command_force() (on the first world tick at or after that time), as
// on a drive behind a bus; state changes (disable, quick stop, fault) act at
// once and drop the forces still in flight.
//
// YAML (the driver's mapping; every key optional):
//   mode: <crane.drive.mode>       # force | velocity
//   force_limit_n: <crane.force_max_n>
//   velocity_limit_mps: <crane.v_max_mps>   # velocity setpoints are clipped to it
//   velocity_gain_n_per_mps: 400.0 # the quick stop's velocity loop
//   speed_lag_s, accel_limit_mps2, jerk_limit_mps3: <crane.drive's>  # velocity mode:
//                                  # the inverter's speed loop (required here when
//                                  # crane.drive gives none)
//   quick_stop_decel_mps2: 0.3     # with the force limit: (M + m) * 0.3 = 7.5 N for the paper's
//   crane stop_velocity_mps: 0.01        # the quick stop is complete below this speed
//   quick_stop_hold: false         # true: hold at rest in kQuickStop instead of disabling
//   command_timeout_s: <3 * crane.period_s>   # no command this long -> quick stop, 0x8250;
//                                  # [2, 20] * crane.period_s; cannot be switched off
//   enable_delay_s: 0.02           # time spent in kEnabling
//   overspeed_mps: <2 * crane.v_max_mps>   # faster than this trips kFault
//   feedback_period_s: 0.001
//   feedback_latency_s: 0.0        # a sample is readable this long after its stamp, [0, 0.1]
//   command_delay_s: 0.0           # dead time: a force acts this long after command_force(), [0,
//   0.1] position_noise_std_m: 0.0 velocity_noise_std_mps: 0.0 seed: 3
//
//   encoder: absolute              # absolute: position = the world's x; incremental:
//                                  # 0 at activate() (an incremental encoder), until homed
//   reference_switch_x_m: <none>   # homing: the reference switch's world x (none: homing
//                                  # on the current position, CiA 402 method 37)
//
// Homing (configure_homing, start_homing): an enabled drive at rest runs its
// speed loop at switch_speed_mps towards the reference switch (within the
// acceleration limit); where it passes the switch the position becomes
// home_offset_m (position = x - switch + home_offset), it stops on its
// speed loop and reports kAttained once at rest, back under command. With
// no switch it homes on the spot (position = home_offset). Commands are
// ignored meanwhile (the stall deadline stays fed by them). Past timeout_s,
// or on quick_stop() / disable() / a fault during it: kError, the quick-stop
// ramp, held at rest with fault_code kFaultHoming (fault_reset() at rest).
// The reference is kept until activate() (incremental) or forget_homing().
//
// One SimDrive per SimWorld: it owns the world's Actuator.
//
// Threads: configure/activate/deactivate at start-up and shut-down; every other
// call is RT (non-blocking, allocation-free).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>

#include "craned/drivers/driver.hpp"
#include "craned/drivers/sim/world.hpp"

namespace craned::drivers::sim {

/// Fault codes of the simulated drive (DriveFeedback::fault_code).
inline constexpr std::uint32_t kFaultOverspeed = 0x8400;  ///< CiA 402 "velocity speed controller"
inline constexpr std::uint32_t kFaultCommandNotFinite = 0xFF01;  ///< a NaN/inf command arrived
/// No command for command_timeout_s while enabled (CiA 301 EMCY "RPDO timeout").
inline constexpr std::uint32_t kFaultCommandTimeout = 0x8250;
/// The homing procedure failed or was aborted (manufacturer-specific range).
inline constexpr std::uint32_t kFaultHoming = 0xFF02;

struct SimDriveConfig {
  bool velocity_mode = false;
  double force_limit_n = 10.0;
  double velocity_limit_mps = 0.3;
  double velocity_gain_n_per_mps = 400.0;  ///< the quick stop's P loop
  /// Velocity mode: the inverter's speed loop (Actuator::kVelocity).
  double speed_lag_s = 0.05;
  double accel_limit_mps2 = 0.4;
  double jerk_limit_mps3 = 100.0;
  double quick_stop_decel_mps2 = 0.3;
  double stop_velocity_mps = 0.01;
  bool quick_stop_hold = false;
  double command_timeout_s = 0.15;  ///< checked against the world's crane.period_s
  double enable_delay_s = 0.02;
  double overspeed_mps = 0.6;
  double feedback_period_s = 0.001;
  double feedback_latency_s = 0.0;
  double command_delay_s = 0.0;
  double position_noise_std_m = 0.0;
  double velocity_noise_std_mps = 0.0;
  std::uint64_t seed = 3;
  bool incremental_encoder = false;            ///< position 0 at activate() until homed
  std::optional<double> reference_switch_x_m;  ///< world x of the reference switch
};

class SimDrive final : public TrolleyDrive {
 public:
  explicit SimDrive(std::shared_ptr<SimWorld> world);

  void configure(const DriverParameters& params) override;
  void configure(const SimDriveConfig& config);
  /// Enables the drive (kEnabled). Fails when not configured.
  Result activate(TimeNs now) override;
  /// Always ends disabled, power stage off.
  void deactivate(TimeNs now) override;

  void enable(TimeNs now) override;
  void disable(TimeNs now) override;
  void quick_stop(TimeNs now) override;
  void fault_reset(TimeNs now) override;
  void command_force(TimeNs now, double force_n) override;
  void command_velocity(TimeNs now, double velocity_mps) override;
  DriveFeedback read(TimeNs now) override;
  Result configure_homing(const HomingParameters& homing) override;
  bool start_homing(TimeNs now) override;

  /// Test hook: the drive loses its reference (an encoder reset): position
  /// 0 here, homing kIdle.
  void forget_homing(TimeNs now);
  DriveHoming homing() const { return homing_; }
  /// Test hook: trips the drive now with `code` (kFault, power stage off).
  void inject_fault(TimeNs now, std::uint32_t code);
  /// Start of the world tick where the last command timeout began its quick
  /// stop; nullopt when none did since configure().
  std::optional<TimeNs> command_timeout_at() const { return timeout_at_; }
  DriveState state() const { return state_; }
  /// Commands refused because they were of the other mode.
  std::uint64_t rejected_commands() const { return rejected_commands_; }
  /// Forces dropped because too many were in flight (Actuator::kMaxPending).
  std::uint64_t dropped_commands() const { return dropped_commands_; }
  const SimDriveConfig& config() const { return config_; }

 private:
  /// Advances the world to `now` and runs the timed transitions.
  void update(TimeNs now);
  void power_off();
  void trip(std::uint32_t code);
  /// kEnabled from now on: the power stage follows commands, the deadline is armed.
  void power_on(TimeNs now);
  void arm_deadline(TimeNs now);
  void homing_step(TimeNs now);
  void homing_fail();

  std::shared_ptr<SimWorld> world_;
  SimDriveConfig config_;
  TimeNs period_ns_ = 1;
  TimeNs latency_ns_ = 0;
  TimeNs command_delay_ns_ = 0;
  TimeNs command_timeout_ns_ = 0;
  std::optional<TimeNs> timeout_at_;
  bool configured_ = false;
  bool active_ = false;
  DriveState state_ = DriveState::kDisabled;
  TimeNs enable_requested_at_ = 0;
  std::uint32_t fault_code_ = 0;
  std::uint64_t rejected_commands_ = 0;
  std::uint64_t dropped_commands_ = 0;
  // Homing.
  bool homing_configured_ = false;
  HomingParameters homing_params_;
  DriveHoming homing_ = DriveHoming::kIdle;
  bool homing_stopping_ = false;  // passed the switch: braking to rest
  TimeNs homing_deadline_ns_ = 0;
  double zero_m_ = 0.0;  // position = world x - zero_m_
};

}  // namespace craned::drivers::sim
