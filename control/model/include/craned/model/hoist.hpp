// The hoist as the plant sees it: the rope length l(t) is a prescribed input
// (the hoist drive's own position/speed loop makes it; the trolley and the
// swing do not load it back measurably), given with its first two
// derivatives, which enter the equations of motion (docs/control.md "Rope
// length from the hoist"):
//
//   (M + m sin^2 theta) x'' = F + m g sin theta cos theta + m l theta'^2 sin theta
//                             - m l'' sin theta
//   l theta'' + 2 l' theta' + x'' cos theta + g sin theta = 0
//
// A hoist profile (the simulated world's `world.hoist:`, a test's hoisting
// run) is a list of segments: from time from_s on, the hoist drives towards
// target_m at speed_mps, within the crane's hoist limits (crane.hoist:
// HoistParams), and stops there. HoistMotion runs such a profile in ticks,
// with the acceleration held over each tick (a trapezoidal speed profile).
//
// Threads: read_hoist_profile and the constructors at start-up (they
// allocate); HoistMotion::tick() and RopeMotion::at() are RT
// (allocation-free).
#pragma once

#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/model/crane_params.hpp"

namespace craned {

/// The rope length and its derivatives at one instant: l (m), l' (m/s,
/// > 0 lowers the payload), l'' (m/s^2, held over a tick).
struct RopeMotion {
  double length_m = 0.0;
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;

  /// A fixed rope of `length_m`.
  static RopeMotion fixed(double length_m) { return RopeMotion{length_m, 0.0, 0.0}; }
  /// The motion `dt_s` later with accel_mps2 held. RT.
  RopeMotion at(double dt_s) const {
    return RopeMotion{length_m + speed_mps * dt_s + 0.5 * accel_mps2 * dt_s * dt_s,
                      speed_mps + accel_mps2 * dt_s, accel_mps2};
  }
};

/// From from_s (s after the start) on, hoist towards target_m at speed_mps.
struct HoistSegment {
  double from_s = 0.0;
  double speed_mps = 0.0;
  double target_m = 0.0;
};

struct HoistProfile {
  std::vector<HoistSegment> segments;  ///< by increasing from_s
  bool empty() const { return segments.empty(); }
};

/// Reads `key` of `holder` (a sequence of {from_s, speed_mps, target_m},
/// strictly: from_s >= 0 and increasing, 0 < speed_mps <= hoist.speed_max_mps,
/// target_m within [hoist.min_length_m, hoist.max_length_m]). A profile
/// needs the crane's hoist (crane.hoist): without it, an error on `key`.
/// Throws config::ConfigError naming the key and value.
HoistProfile read_hoist_profile(config::MapReader& holder, const std::string& key,
                                const HoistParams& hoist);

/// Runs a HoistProfile from a start length, in ticks. Each tick the hoist
/// asks for the speed towards the active segment's target, the segment's
/// speed or less: at most the speed at the tick's end from which it can still
/// stop at the target at a_max (so that it never runs past a target, and
/// never past the range's ends), and reaches for it within |l''| <= a_max; at
/// the target (within max(1 um, a_max dt^2)) it stops and holds. Before the
/// first segment, and with an empty profile, the rope holds its length.
class HoistMotion {
 public:
  HoistMotion() = default;
  HoistMotion(const HoistParams& hoist, HoistProfile profile, double start_length_m);

  /// Back to the start length at rest (time 0).
  void reset(double start_length_m);
  /// RT. The rope's motion over the tick [t_s, t_s + dt_s) (its state at
  /// the tick's start and the acceleration held over it); advances to the
  /// tick's end. t_s: seconds since the start (the profile's clock).
  RopeMotion tick(double t_s, double dt_s);
  /// The rope at the end of the last tick (at rest before the first).
  const RopeMotion& now() const { return now_; }
  bool active() const { return !profile_.empty(); }

 private:
  HoistParams hoist_;
  HoistProfile profile_;
  RopeMotion now_;
};

}  // namespace craned
