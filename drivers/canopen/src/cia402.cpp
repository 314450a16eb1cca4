#include "craned/drivers/canopen/cia402.hpp"

#include <cmath>
#include <limits>
#include <numbers>

namespace craned::drivers::canopen {

const char* to_string(Cia402State s) {
  switch (s) {
    case Cia402State::kUnknown:
      return "unknown";
    case Cia402State::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case Cia402State::kSwitchOnDisabled:
      return "switch on disabled";
    case Cia402State::kReadyToSwitchOn:
      return "ready to switch on";
    case Cia402State::kSwitchedOn:
      return "switched on";
    case Cia402State::kOperationEnabled:
      return "operation enabled";
    case Cia402State::kQuickStopActive:
      return "quick stop active";
    case Cia402State::kFaultReactionActive:
      return "fault reaction active";
    case Cia402State::kFault:
      return "fault";
  }
  return "?";
}

Cia402State decode_statusword(std::uint16_t sw) {
  // The table of CiA 402 (protocols.md); the 0x4F rows first.
  switch (sw & 0x4F) {
    case 0x00:
      return Cia402State::kNotReadyToSwitchOn;
    case 0x40:
      return Cia402State::kSwitchOnDisabled;
    case 0x0F:
      return Cia402State::kFaultReactionActive;
    case 0x08:
      return Cia402State::kFault;
    default:
      break;
  }
  switch (sw & 0x6F) {
    case 0x21:
      return Cia402State::kReadyToSwitchOn;
    case 0x23:
      return Cia402State::kSwitchedOn;
    case 0x27:
      return Cia402State::kOperationEnabled;
    case 0x07:
      return Cia402State::kQuickStopActive;
    default:
      return Cia402State::kUnknown;
  }
}

std::uint16_t statusword_for(Cia402State s) {
  switch (s) {
    case Cia402State::kNotReadyToSwitchOn:
      return 0x0000;
    case Cia402State::kSwitchOnDisabled:
      return 0x0040;
    case Cia402State::kReadyToSwitchOn:
      return 0x0021;
    case Cia402State::kSwitchedOn:
      return 0x0023;
    case Cia402State::kOperationEnabled:
      return 0x0027;
    case Cia402State::kQuickStopActive:
      return 0x0007;
    case Cia402State::kFaultReactionActive:
      return 0x000F;
    case Cia402State::kFault:
      return 0x0008;
    case Cia402State::kUnknown:
      return 0x0001;  // matches no row
  }
  return 0x0001;
}

std::uint16_t enable_walk_controlword(Cia402State s) {
  switch (s) {
    case Cia402State::kSwitchOnDisabled:
      return kCwShutdown;
    case Cia402State::kReadyToSwitchOn:
      return kCwSwitchOn;
    case Cia402State::kSwitchedOn:
      return kCwEnableOperation;
    case Cia402State::kOperationEnabled:
      return kCwEnableOperation;
    default:
      return kCwDisableVoltage;
  }
}

namespace {
template <typename Int>
Int saturate(double v, double lo, double hi) {
  if (std::isnan(v)) return 0;
  if (v < lo) v = lo;
  if (v > hi) v = hi;
  return static_cast<Int>(std::lround(v));
}
}  // namespace

std::int16_t DriveScaling::torque_permille(double force_n, std::int16_t limit_permille) const {
  const double permille =
      direction * force_n * drum_radius_m / gear_ratio / rated_torque_nm * 1000.0;
  const double lim = std::abs(static_cast<double>(limit_permille));
  return saturate<std::int16_t>(permille, -lim, lim);
}

double DriveScaling::force_n(std::int16_t torque_permille) const {
  return direction * static_cast<double>(torque_permille) / 1000.0 * rated_torque_nm * gear_ratio /
         drum_radius_m;
}

std::int32_t DriveScaling::velocity_counts_per_s(double velocity_mps) const {
  const double cps = direction * velocity_mps / (2.0 * std::numbers::pi * drum_radius_m) *
                     gear_ratio * counts_per_motor_rev;
  return saturate<std::int32_t>(cps, std::numeric_limits<std::int32_t>::min(),
                                std::numeric_limits<std::int32_t>::max());
}

double DriveScaling::velocity_mps(std::int32_t counts_per_s) const {
  return direction * static_cast<double>(counts_per_s) / counts_per_motor_rev / gear_ratio * 2.0 *
         std::numbers::pi * drum_radius_m;
}

std::uint32_t DriveScaling::decel_counts_per_s2(double decel_mps2) const {
  // A deceleration has no direction: the magnitude of the velocity scaling.
  const double c = std::abs(decel_mps2) / (2.0 * std::numbers::pi * drum_radius_m) * gear_ratio *
                   counts_per_motor_rev;
  return saturate<std::uint32_t>(c, 0.0, std::numeric_limits<std::uint32_t>::max());
}

double DriveScaling::decel_mps2(std::uint32_t counts_per_s2) const {
  return static_cast<double>(counts_per_s2) / counts_per_motor_rev / gear_ratio * 2.0 *
         std::numbers::pi * drum_radius_m;
}

double DriveScaling::position_m(std::int32_t counts) const {
  return direction * static_cast<double>(counts) / counts_per_motor_rev / gear_ratio * 2.0 *
         std::numbers::pi * drum_radius_m;
}

std::int32_t DriveScaling::position_counts(double position_m) const {
  const double c = direction * position_m / (2.0 * std::numbers::pi * drum_radius_m) * gear_ratio *
                   counts_per_motor_rev;
  return saturate<std::int32_t>(c, std::numeric_limits<std::int32_t>::min(),
                                std::numeric_limits<std::int32_t>::max());
}

}  // namespace craned::drivers::canopen
