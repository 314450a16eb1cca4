// CiA 402 drive profile: statusword decoding, controlword commands, the
// enable walk, and the conversions between trolley SI units and drive units.
// Pure functions and plain data, RT-safe.
#pragma once

#include <cstdint>

namespace craned::drivers::canopen {

// Objects.
inline constexpr std::uint16_t kObjControlword = 0x6040;
inline constexpr std::uint16_t kObjStatusword = 0x6041;
/// I16: what the drive does on a communication fault: 0 nothing, 1 fault,
/// 2 disable voltage, 3 quick stop.
inline constexpr std::uint16_t kObjAbortConnection = 0x6007;
inline constexpr std::uint16_t kObjQuickStopOption = 0x605A;
/// U32: quick-stop deceleration, velocity units (counts/s) per s.
inline constexpr std::uint16_t kObjQuickStopDecel = 0x6085;
inline constexpr std::uint16_t kObjModeOfOperation = 0x6060;
inline constexpr std::uint16_t kObjModeDisplay = 0x6061;
inline constexpr std::uint16_t kObjPositionActual = 0x6064;
inline constexpr std::uint16_t kObjVelocityActual = 0x606C;
inline constexpr std::uint16_t kObjTargetTorque = 0x6071;
inline constexpr std::uint16_t kObjTorqueActual = 0x6077;
inline constexpr std::uint16_t kObjTargetVelocity = 0x60FF;
inline constexpr std::uint16_t kObjConsumerHeartbeat = 0x1016;
inline constexpr std::uint16_t kObjProducerHeartbeat = 0x1017;
/// RPDO1 communication parameters; sub 5: event timer = receive timeout, ms.
inline constexpr std::uint16_t kObjRpdo1Comm = 0x1400;

// Homing (CiA 402 homing mode): method I8, speeds U32 (sub 1 search for
// switch, sub 2 search for zero), acceleration U32, home offset I32.
inline constexpr std::uint16_t kObjHomeOffset = 0x607C;
inline constexpr std::uint16_t kObjHomingMethod = 0x6098;
inline constexpr std::uint16_t kObjHomingSpeeds = 0x6099;
inline constexpr std::uint16_t kObjHomingAccel = 0x609A;
inline constexpr std::int8_t kModeHoming = 6;
/// Controlword bit 4 in homing mode: homing operation start (on its rising edge).
inline constexpr std::uint16_t kCwHomingStart = 0x0010;
/// Statusword bits in homing mode.
inline constexpr std::uint16_t kSwTargetReached = 1U << 10;
inline constexpr std::uint16_t kSwHomingAttained = 1U << 12;
inline constexpr std::uint16_t kSwHomingError = 1U << 13;

inline constexpr std::int8_t kModeCsv = 9;   ///< cyclic synchronous velocity
inline constexpr std::int8_t kModeCst = 10;  ///< cyclic synchronous torque

// Controlword commands.
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCwQuickStop = 0x0002;
inline constexpr std::uint16_t kCwShutdown = 0x0006;
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;
inline constexpr std::uint16_t kCwFaultReset = 0x0080;  ///< acts on the 0 -> 1 edge of bit 7

enum class Cia402State : std::uint8_t {
  kUnknown,  ///< a statusword matching no row of the table
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};

const char* to_string(Cia402State s);
Cia402State decode_statusword(std::uint16_t sw);
/// The statusword a drive in `s` shows (bits of the table only; for the simulator).
std::uint16_t statusword_for(Cia402State s);

/// The next controlword on the way to Operation enabled, from `s`:
/// switch on disabled -> 0x06, ready -> 0x07, switched on -> 0x0F, enabled -> 0x0F,
/// quick stop active -> 0x00 (back to switch on disabled first). In fault
/// states and unknown states: 0x00 (the walk never resets a fault).
std::uint16_t enable_walk_controlword(Cia402State s);

/// Trolley <-> drive units. gear_ratio = motor revolutions per drum
/// revolution; the trolley moves drum_radius_m per radian of the drum;
/// velocities in encoder counts per second (factor group at 1).
struct DriveScaling {
  double drum_radius_m = 0.05;
  double gear_ratio = 10.0;
  double rated_torque_nm = 1.0;  ///< 0x6076, what 1000 per mille means
  double counts_per_motor_rev = 4096.0;
  double direction = 1.0;  ///< -1 when positive torque drives the trolley to -x

  /// CST: F * r / gear / rated * 1000, saturated to +-limit_permille.
  std::int16_t torque_permille(double force_n, std::int16_t limit_permille) const;
  double force_n(std::int16_t torque_permille) const;
  /// CSV: v / (2 pi r) * gear * counts, saturated to the int32 range.
  std::int32_t velocity_counts_per_s(double velocity_mps) const;
  /// A deceleration (m/s^2, > 0) as counts/s^2, saturated to the uint32 range.
  std::uint32_t decel_counts_per_s2(double decel_mps2) const;
  double decel_mps2(std::uint32_t counts_per_s2) const;
  double velocity_mps(std::int32_t counts_per_s) const;
  double position_m(std::int32_t counts) const;
  std::int32_t position_counts(double position_m) const;
};

}  // namespace craned::drivers::canopen
