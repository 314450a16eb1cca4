#include "craned/perception/obstacle_detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace craned::perception {
namespace {

using config::Range;
using drivers::RangeScan;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Parameter interval [t_in, t_out] (t >= 0) of the ray o + t d inside the box
// [s0, s1] x [y0, y1]; false when the ray misses it.
bool ray_box(double os, double oy, double ds, double dy, double s0, double s1, double y0, double y1,
             double& t_in, double& t_out) {
  t_in = 0.0;
  t_out = kInf;
  const double o[2] = {os, oy}, d[2] = {ds, dy}, lo[2] = {s0, y0}, hi[2] = {s1, y1};
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t_in = std::max(t_in, ta);
    t_out = std::min(t_out, tb);
  }
  return t_out >= t_in;
}

}  // namespace

PayloadEnvelope read_payload_envelope(config::MapReader& r) {
  PayloadEnvelope p;
  p.width_m = r.number("width_m", Range::open_closed(0.0, 100.0));
  p.height_m = r.number("height_m", Range::open_closed(0.0, 100.0));
  p.expansion_k = r.number("expansion_k", Range::closed(0.0, 10.0));
  r.finish();
  return p;
}

ObstacleDetectorConfig read_obstacle_detector_config(config::MapReader& r) {
  ObstacleDetectorConfig c;
  drivers::refuse_scanner_mount_keys(r, "drivers.range_scanners[i].mount");
  c.lateral_margin_m =
      r.number_or("lateral_margin_m", c.lateral_margin_m, Range::closed(0.0, 10.0));
  c.look_ahead_m = r.number_or("look_ahead_m", c.look_ahead_m, Range::open_closed(0.0, 1000.0));
  c.cluster_gap_m = r.number_or("cluster_gap_m", c.cluster_gap_m, Range::open_closed(0.0, 10.0));
  c.min_cluster_points =
      static_cast<int>(r.integer_or("min_cluster_points", c.min_cluster_points, 1, 100));
  c.min_object_width_m =
      r.number_or("min_object_width_m", c.min_object_width_m, Range::open_closed(0.0, 10.0));
  c.max_blind_fraction =
      r.number_or("max_blind_fraction", c.max_blind_fraction, Range::closed(0.0, 1.0));
  c.fusion_tolerance_m =
      r.number_or("fusion_tolerance_m", c.fusion_tolerance_m, Range::closed(0.0, 1.0));
  r.finish();
  return c;
}

ObstacleDetector::ObstacleDetector(const CraneParams& crane, const PayloadEnvelope& payload,
                                   config::MapReader& section)
    : ObstacleDetector(crane, payload, read_obstacle_detector_config(section)) {}

ObstacleDetector::ObstacleDetector(const CraneParams& crane, const PayloadEnvelope& payload,
                                   const ObstacleDetectorConfig& config)
    : crane_(crane), payload_(payload), config_(config) {
  const auto n = static_cast<std::size_t>(RangeScan::kMaxBeams);
  px_.resize(n);
  py_.resize(n);
  range_.resize(n);
  beam_.resize(n);
  clusters_.resize(n);
}

ObstacleDetector::Corridor ObstacleDetector::corridor(double theta_rad, int direction) const {
  const double dir = direction < 0 ? -1.0 : 1.0;
  const double expand = 1.0 + payload_.expansion_k;
  Corridor c;
  c.half_width_m = 0.5 * payload_.height_m * expand + config_.lateral_margin_m;
  c.s_rear_m = dir * crane_.rope_length_m * std::sin(theta_rad) - 0.5 * payload_.width_m * expand;
  c.s_front_m = std::max(config_.look_ahead_m, c.s_rear_m);
  return c;
}

std::uint64_t ObstacleDetector::coverage_mask(const RangeScan& scan, int direction) const {
  const int n = std::clamp(scan.count, 0, RangeScan::kMaxBeams);
  const double step = static_cast<double>(scan.angle_step_rad);
  if (!scan.header.valid || n == 0 || !std::isfinite(step) || step == 0.0) return 0;
  const double dir = direction < 0 ? -1.0 : 1.0;
  const double expand = 1.0 + payload_.expansion_k;
  const double half_width = 0.5 * payload_.height_m * expand + config_.lateral_margin_m;
  const double s0 = std::min(0.5 * payload_.width_m * expand, config_.look_ahead_m);
  const double s1 = config_.look_ahead_m;
  const double range_min = std::max(0.0, static_cast<double>(scan.range_min_m));
  const double range_max = scan.range_max_m > 0.0f ? static_cast<double>(scan.range_max_m) : kInf;
  const double fov = (n - 1) * std::abs(step);
  const drivers::ScannerMount& m = config_.mount;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  std::uint64_t mask = 0;
  for (int line = 0; line < 3; ++line) {
    const double y = (line - 1) * half_width;
    for (int k = 0; k < kCoverageStations; ++k) {
      const double s = s0 + (s1 - s0) * k / (kCoverageStations - 1);
      const double dx = dir * s - m.x_offset_m, dy = y - m.y_offset_m;
      const double r = std::hypot(dx, dy);
      // The point's bearing from the first beam, in the beams' sense of rotation.
      double a = std::atan2(dy, dx) - m.yaw_rad - static_cast<double>(scan.angle_start_rad);
      if (step < 0.0) a = -a;
      a = std::fmod(a, kTwoPi);
      if (a < 0.0) a += kTwoPi;
      const bool in_fov = a <= fov + 1e-9 || fov >= kTwoPi - std::abs(step) - 1e-9;
      if (in_fov && r >= range_min && r <= range_max) {
        mask |= std::uint64_t{1} << (line * kCoverageStations + k);
      }
    }
  }
  return mask;
}

ObstacleDetection ObstacleDetector::detect(const RangeScan& scan, double theta_rad, int direction) {
  ObstacleDetection out;
  out.stamp_ns = scan.header.stamp_ns;
  out.sequence = scan.header.sequence;
  const int n = std::clamp(scan.count, 0, RangeScan::kMaxBeams);
  const double step = static_cast<double>(scan.angle_step_rad);
  if (!scan.header.valid || n == 0 || !std::isfinite(step) || step == 0.0 ||
      !std::isfinite(theta_rad)) {
    out.degraded = true;
    return out;
  }
  const double dir = direction < 0 ? -1.0 : 1.0;
  const Corridor c = corridor(theta_rad, direction);
  const double range_min = std::max(0.0, static_cast<double>(scan.range_min_m));
  const double range_max = scan.range_max_m > 0.0f ? static_cast<double>(scan.range_max_m) : kInf;
  const drivers::ScannerMount& m = config_.mount;
  const double abs_step = std::abs(step);

  auto inside = [&](double x, double y) {
    const double s = dir * x;
    return s >= c.s_rear_m && s <= c.s_front_m && std::abs(y) <= c.half_width_m;
  };

  // 1. Valid returns into crane coordinates; which beams cross the corridor (between
  // range_min and range_max), and which of those are blind.
  int np = 0;
  for (int i = 0; i < n; ++i) {
    const double phi = m.yaw_rad + static_cast<double>(scan.angle_start_rad) + i * step;
    const double dx = std::cos(phi), dy = std::sin(phi);
    const double r = static_cast<double>(scan.range_m[static_cast<std::size_t>(i)]);
    const bool valid = std::isfinite(r) && r > 0.0 && r >= range_min && r <= range_max;
    double t_in = 0.0, t_out = 0.0;
    const bool crosses = ray_box(dir * m.x_offset_m, m.y_offset_m, dir * dx, dy, c.s_rear_m,
                                 c.s_front_m, -c.half_width_m, c.half_width_m, t_in, t_out) &&
                         t_in <= range_max && t_out >= range_min;
    if (crosses) {
      ++out.corridor_beams;
      if (!valid || r < t_in) ++out.blind_beams;
    }
    if (valid) {
      px_[np] = m.x_offset_m + r * dx;
      py_[np] = m.y_offset_m + r * dy;
      range_[np] = r;
      beam_[np] = i;
      ++np;
    }
  }

  // 2. Clusters of consecutive returns.
  auto joins = [&](int a, int b, int skipped) {
    const double gap = std::max(config_.cluster_gap_m,
                                3.0 * std::min(range_[a], range_[b]) * abs_step * (skipped + 1));
    return std::hypot(px_[a] - px_[b], py_[a] - py_[b]) <= gap;
  };
  auto add_point = [&](Cluster& k, int p) {
    ++k.count;
    k.last_point = p;
    k.min_range = std::min(k.min_range, range_[p]);
    if (inside(px_[p], py_[p]) && dir * px_[p] < k.nearest_s) {
      k.in_corridor = true;
      k.nearest_s = dir * px_[p];
      k.nearest_y = py_[p];
    }
  };
  int nc = 0;
  for (int p = 0; p < np; ++p) {
    if (p == 0 || !joins(p - 1, p, beam_[p] - beam_[p - 1] - 1)) {
      clusters_[nc++] = Cluster{p, p, 0, false, kInf, 0.0, kInf};
    }
    add_point(clusters_[nc - 1], p);
  }
  // A full-circle scan: the last cluster continues into the first one.
  const bool full_circle = n * abs_step >= 2.0 * std::numbers::pi - 0.5 * abs_step;
  if (full_circle && nc >= 2 && joins(np - 1, 0, beam_[0] + n - beam_[np - 1] - 1)) {
    Cluster& first = clusters_[0];
    const Cluster& last = clusters_[nc - 1];
    first.count += last.count;
    first.first_point =
        last.first_point;  // the merged cluster runs from last's start round to first's end
    first.min_range = std::min(first.min_range, last.min_range);
    if (last.in_corridor && last.nearest_s < first.nearest_s) {
      first.in_corridor = true;
      first.nearest_s = last.nearest_s;
      first.nearest_y = last.nearest_y;
    }
    --nc;
  }

  // 3. The nearest cluster big enough to be an object.
  const double min_w = config_.min_object_width_m;
  for (int k = 0; k < nc; ++k) {
    const Cluster& cl = clusters_[k];
    if (!cl.in_corridor) continue;
    ++out.clusters;
    const double beams_of_smallest = 0.5 * min_w / (cl.min_range * abs_step);
    const int required = static_cast<int>(std::clamp(
        std::floor(beams_of_smallest), 1.0, static_cast<double>(config_.min_cluster_points)));
    const double width = std::hypot(px_[cl.first_point] - px_[cl.last_point],
                                    py_[cl.first_point] - py_[cl.last_point]);
    if (cl.count < required && width < 0.5 * min_w) {
      ++out.rejected_clusters;
      continue;
    }
    if (!out.present || cl.nearest_s < out.distance_m) {
      out.present = true;
      out.distance_m = cl.nearest_s;
      out.lateral_m = cl.nearest_y;
      out.width_m = width;
      out.points = cl.count;
    }
  }

  out.degraded = out.corridor_beams == 0 || static_cast<double>(out.blind_beams) >
                                                config_.max_blind_fraction * out.corridor_beams;
  out.coverage_mask = out.degraded ? 0 : coverage_mask(scan, direction);
  return out;
}

}  // namespace craned::perception
