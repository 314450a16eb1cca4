// Samples exchanged between drivers and the control loop. Fixed size, no heap:
// they are copied inside the real-time cycle. Every sample says when it was
// taken, which one it is, and whether it can be used.
#pragma once

#include <array>
#include <cstdint>

namespace craned::drivers {

/// Nanoseconds on the loop's clock: CLOCK_MONOTONIC in real time, the
/// simulated clock with --clock sim. Always supplied by the caller.
using TimeNs = std::int64_t;

inline constexpr TimeNs kNsPerSecond = 1'000'000'000;
inline constexpr double to_seconds(TimeNs t) {
  return static_cast<double>(t) * 1e-9;
}
inline constexpr TimeNs from_seconds(double s) {
  return static_cast<TimeNs>(s * 1e9);
}

struct SampleHeader {
  TimeNs stamp_ns = 0;         ///< when the quantity was measured (not when it was read)
  std::uint32_t sequence = 0;  ///< increments by one for every new sample from the source
  bool valid = false;          ///< false: the source says the value must not be used
};

/// One reading of the swing-angle encoder.
struct SwingSample {
  SampleHeader header;
  double theta_rad = 0.0;  ///< swing angle, positive with the payload ahead (+x)
};

/// One 2D scan in the scanner's own frame: beam i points at
/// angle_start_rad + i * angle_step_rad (counter-clockwise, 0 = the scanner's x axis).
struct RangeScan {
  static constexpr int kMaxBeams = 1441;  ///< 0.25 deg over 360 deg
  SampleHeader header;
  int count = 0;  ///< beams used in range_m
  float angle_start_rad = 0.0f;
  float angle_step_rad = 0.0f;
  float range_min_m = 0.0f;  ///< closer returns are not trusted
  float range_max_m = 0.0f;  ///< beyond this the scanner sees nothing
  /// Range per beam, m. 0, negative or NaN: no echo (invalid, never "clear").
  std::array<float, kMaxBeams> range_m{};
};

enum class DriveState : std::uint8_t {
  kDisabled = 0,  ///< power stage off; the trolley is braked or coasting
  kEnabling,      ///< walking its state machine towards kEnabled
  kEnabled,       ///< follows force / velocity commands
  kQuickStop,     ///< decelerating by itself on its quick-stop ramp
  kFault,         ///< tripped; needs fault_reset() and enable()
};

const char* to_string(DriveState s);

/// The drive's own homing procedure (CiA 402 homing mode 6, or the sim
/// drive's), as the drive reports it. A drive without one stays kIdle.
enum class DriveHoming : std::uint8_t {
  kIdle = 0,  ///< not homing; the position is not referenced by a homing of this activation
  kRunning,   ///< started, not finished
  kAttained,  ///< finished: the position is referenced (statusword bit 12), back in the
              ///< cyclic mode; lost again on a drive reboot, re-activation or fault
  kError,     ///< failed (statusword bit 13, an SDO error, the drive's timeout): the
              ///< driver latched a fault (the drive stopped, fault_code says why)
};

const char* to_string(DriveHoming h);

/// A homing procedure in SI units at the trolley (craned.yaml homing.drive,
/// handed to TrolleyDrive::configure_homing; the driver converts to its units).
struct HomingParameters {
  int method = 37;                 ///< CiA 402 0x6098 (37: on the current position)
  double switch_speed_mps = 0.05;  ///< 0x6099:1, search for the switch
  double zero_speed_mps = 0.01;    ///< 0x6099:2, search for zero (the switch's edge)
  double acceleration_mps2 = 0.1;  ///< 0x609A
  double home_offset_m = 0.0;      ///< 0x607C: the drive's position at the home point
  double timeout_s = 60.0;         ///< the drive's own limit on the whole procedure
};

/// Trolley drive feedback, SI units at the trolley.
struct DriveFeedback {
  SampleHeader header;
  double position_m = 0.0;
  double velocity_mps = 0.0;
  double force_n = 0.0;  ///< actual force if the drive reports it, else the last command
  DriveState state = DriveState::kDisabled;
  std::uint32_t fault_code = 0;             ///< driver-specific (e.g. CiA 301 EMCY code), 0 = none
  DriveHoming homing = DriveHoming::kIdle;  ///< the drive's homing procedure
};

}  // namespace craned::drivers
