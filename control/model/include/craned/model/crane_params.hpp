// Physical parameters of the crane and its limits, loaded from the `crane:`
// section of a YAML file (config/crane.yaml holds the paper's crane), with
// the travel drive's description (`crane.drive`, DriveParams below).
#pragma once

#include <cstdint>
#include <string>

#include "craned/config/config_reader.hpp"

namespace craned {

/// How the trolley's travel drive takes its command (`crane.drive`):
///
///   force     the drive applies the commanded force (CiA 402 cyclic
///             synchronous torque, CST): the controllers' input is F in N;
///   velocity  the drive's own speed loop tracks the commanded speed (CiA
///             402 cyclic synchronous velocity, CSV; a frequency inverter in
///             speed control): the controllers' input is a speed setpoint in
///             m/s, and the trolley's acceleration is what the speed loop
///             makes of it. Modelled as a first-order lag of time constant
///             speed_lag_s (dv/dt = (u - v) / tau), limited to
///             |dv/dt| <= accel_limit_mps2 and |d2v/dt2| <= jerk_limit_mps3,
///             within the drive's force limit crane.force_max_n.
///
/// The velocity-mode parameters may be given in force mode too (so that a
/// tool's --drive velocity can switch); they act only in velocity mode.
struct DriveParams {
  enum class Mode : std::uint8_t { kForce, kVelocity };
  Mode mode = Mode::kForce;
  bool has_speed_loop = false;    ///< the three values below were configured
  double speed_lag_s = 0.04;      ///< tau: closed-loop time constant of the speed loop, s
  double accel_limit_mps2 = 0.4;  ///< the drive's acceleration limit (ramp), m/s^2
  double jerk_limit_mps3 = 40.0;  ///< the drive's jerk limit (ramp rounding), m/s^3
};

/// The hoist (`crane.hoist`, optional): the rope length is not a constant
/// but a prescribed input l(t) that the hoist's own position/speed loop
/// makes (craned/model/hoist.hpp; the plant's l' and l'' terms,
/// docs/control.md "Rope length from the hoist"). Absent (configured false):
/// the rope has the fixed length crane.rope_length_m, as it always had.
/// crane.rope_length_m stays the nominal length (the one the learned
/// safe-distance model is for) and must lie in [min_length_m, max_length_m].
struct HoistParams {
  bool configured = false;
  double min_length_m = 0.0;    ///< shortest rope the hoist makes (upper limit switch), m
  double max_length_m = 0.0;    ///< longest rope (lower limit switch), m
  double speed_max_mps = 0.0;   ///< |l'| limit of the hoist drive, m/s
  double accel_max_mps2 = 0.0;  ///< |l''| limit of the hoist drive's ramp, m/s^2
};

/// "force" / "velocity".
const char* to_string(DriveParams::Mode mode);

struct CraneParams {
  double trolley_mass_kg = 20.0;  ///< M
  double payload_mass_kg = 5.0;   ///< m
  double rope_length_m = 1.6;     ///< l
  double gravity_mps2 = 9.8;      ///< g
  double period_s = 0.05;         ///< T, the control period
  double theta_max_rad = 0.02;    ///< the swing limit
  double force_max_n = 10.0;      ///< |F| limit on the trolley
  double v_max_mps = 0.3;         ///< trolley speed limit
  DriveParams drive;              ///< the travel drive (crane.drive; default: force)
  HoistParams hoist;              ///< the hoist (crane.hoist; default: none, fixed rope)

  bool velocity_mode() const { return drive.mode == DriveParams::Mode::kVelocity; }
  /// Small-swing angular frequency of the linearised plant, rad/s: with the
  /// trolley free (force mode) sqrt((M+m) g / (l M)); with the trolley held
  /// by the drive's speed loop (velocity mode) sqrt(g / l).
  double swing_frequency_radps() const;
  /// The largest steady deceleration that keeps the swing within theta_max
  /// and the drive within its limit: min(F_max / (M+m), g theta_max) in
  /// force mode, min(accel_limit, g theta_max) in velocity mode, m/s^2.
  double stopping_deceleration_mps2() const;
  /// Swing amplitude of a state: sqrt(theta^2 + (l/g) theta_dot^2), rad.
  double swing_amplitude_rad(double theta_rad, double theta_dot_radps) const;
};

/// Reads and validates the mapping (every key required, finite, in range; no
/// unknown keys; `drive:` and `hoist:` optional, see DriveParams and
/// HoistParams). Throws
/// config::ConfigError naming the key and value.
CraneParams read_crane_params(config::MapReader& reader);
/// Switches the drive to `mode` (a tool's --drive). Velocity mode needs the
/// speed-loop parameters: throws std::invalid_argument naming the missing
/// keys when crane.drive did not give them, or when the acceleration limit
/// needs more force than force_max_n.
void set_drive_mode(CraneParams& params, DriveParams::Mode mode);
/// Checks the velocity-mode parameters against the rest of the crane (the
/// force the acceleration limit needs); "" when they fit, else the reason.
std::string check_speed_loop(const CraneParams& params);
/// Reads the `crane:` section of `file`.
CraneParams load_crane_params(const std::string& file);

/// A short stable text identifying the parameters (for learned-model files).
/// In force mode it is the text it has always been (the drive's speed-loop
/// values do not act); in velocity mode it ends with the drive's mode and
/// parameters, so that a model learned for one drive is refused for another.
std::string fingerprint(const CraneParams& p);

}  // namespace craned
