#include "craned/model/hoist.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace craned {

HoistProfile read_hoist_profile(config::MapReader& holder, const std::string& key,
                                const HoistParams& hoist) {
  using config::Range;
  HoistProfile profile;
  if (!hoist.configured) {
    holder.node(key);  // mark it read: the error is about it, not "unknown key"
    holder.fail(key,
                "a hoist profile needs the crane's hoist (crane.hoist: min_length_m, "
                "max_length_m, speed_max_mps, accel_max_mps2)");
  }
  double previous = -1.0;
  for (auto& seg : holder.maps(key)) {
    HoistSegment s;
    s.from_s = seg.number("from_s", Range::closed(0.0, 1e6));
    s.speed_mps = seg.number("speed_mps", Range::open_closed(0.0, hoist.speed_max_mps));
    s.target_m = seg.number("target_m", Range::closed(hoist.min_length_m, hoist.max_length_m));
    if (!(s.from_s > previous)) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "= %.6g s: not after the previous segment's %.6g s", s.from_s,
                    previous);
      seg.fail("from_s", buf);
    }
    previous = s.from_s;
    seg.finish();
    profile.segments.push_back(s);
  }
  return profile;
}

HoistMotion::HoistMotion(const HoistParams& hoist, HoistProfile profile, double start_length_m)
    : hoist_(hoist), profile_(std::move(profile)), now_(RopeMotion::fixed(start_length_m)) {}

void HoistMotion::reset(double start_length_m) {
  now_ = RopeMotion::fixed(start_length_m);
}

RopeMotion HoistMotion::tick(double t_s, double dt_s) {
  RopeMotion start = now_;
  start.accel_mps2 = 0.0;
  if (!(dt_s > 0.0)) return start;
  const HoistSegment* active = nullptr;
  for (const HoistSegment& s : profile_.segments) {
    if (s.from_s <= t_s) active = &s;
  }
  const double a_max = hoist_.accel_max_mps2;
  double wanted = 0.0;  // speed asked for, m/s
  bool arrived = true;
  if (active != nullptr) {
    const double d = active->target_m - start.length_m;
    const double tolerance = std::max(1e-6, a_max * dt_s * dt_s);
    arrived = std::abs(d) <= tolerance && std::abs(start.speed_mps) <= a_max * dt_s;
    if (!arrived) {
      // The fastest speed at the tick's end from which, at a_max, the hoist
      // still stops at the target: (v0 + v1) dt / 2 + v1^2 / (2 a_max) = |d|
      // (v0 towards the target positive), so it never runs past it.
      const double v0 = std::copysign(1.0, d) * start.speed_mps;
      const double q = std::abs(d) - 0.5 * v0 * dt_s;
      const double half = 0.5 * a_max * dt_s;
      const double v1 = q > 0.0 ? -half + std::sqrt(half * half + 2.0 * a_max * q) : 0.0;
      wanted = std::copysign(std::min(active->speed_mps, v1), d);
    }
  } else {
    arrived = std::abs(start.speed_mps) <= a_max * dt_s;
  }
  start.accel_mps2 = std::clamp((wanted - start.speed_mps) / dt_s, -a_max, a_max);
  now_ = start.at(dt_s);
  if (arrived) now_.speed_mps = 0.0;  // stopped (the last bit of speed within a tick)
  now_.accel_mps2 = 0.0;
  return start;
}

}  // namespace craned
