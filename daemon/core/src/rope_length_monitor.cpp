#include "craned/daemon/rope_length_monitor.hpp"

#include <cmath>

namespace craned::daemon {

RopeLengthLimits rope_length_limits(const CraneParams& crane, double margin_m,
                                    double covered_tolerance_m) {
  RopeLengthLimits l;
  l.min_length_m = crane.hoist.min_length_m;
  l.max_length_m = crane.hoist.max_length_m;
  l.speed_max_mps = crane.hoist.speed_max_mps;
  l.margin_m = margin_m;
  l.model_length_m = crane.rope_length_m;
  l.covered_tolerance_m = covered_tolerance_m;
  return l;
}

bool RopeLengthMonitor::plausible(const drivers::RopeLengthSample& s) const {
  const double l = s.length_m;
  if (!std::isfinite(l)) return false;
  if (l < limits_.min_length_m - limits_.margin_m || l > limits_.max_length_m + limits_.margin_m) {
    return false;
  }
  if (!have_length_) return true;
  // The hoist cannot move faster than its speed limit between two stamps.
  const double dt_s = drivers::to_seconds(s.header.stamp_ns - length_stamp_ns_);
  if (!(dt_s >= 0.0)) return false;  // stamped before the last one: not a new measurement
  return std::abs(l - length_m_) <= limits_.speed_max_mps * dt_s + limits_.margin_m;
}

RopeLengthMonitor::Verdict RopeLengthMonitor::check(const drivers::RopeLengthSample& s,
                                                    TimeNs now_ns) {
  Verdict v;
  const bool ok = plausible(s);
  v.status = freshness_.check(true, s.header, now_ns, ok);
  v.fresh = v.status == SampleStatus::kFresh;
  v.implausible = v.status == SampleStatus::kInvalid && s.header.valid && !ok;
  if (v.fresh) {
    have_length_ = true;
    length_m_ = s.length_m;
    length_stamp_ns_ = s.header.stamp_ns;
    v.outside_model = std::abs(s.length_m - limits_.model_length_m) > limits_.covered_tolerance_m;
  }
  return v;
}

}  // namespace craned::daemon
