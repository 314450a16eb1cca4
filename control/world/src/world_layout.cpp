#include "craned/world/world_layout.hpp"

#include <algorithm>
#include <cmath>

namespace craned::world {
namespace {

using config::Range;

constexpr double kInf = std::numeric_limits<double>::infinity();

Obstacle read_obstacle(config::MapReader& r) {
  Obstacle o;
  o.name = r.string_or("name", "");
  o.shape = r.choice("shape", {"circle", "box"}) == "box" ? Obstacle::Shape::kBox
                                                          : Obstacle::Shape::kCircle;
  o.x_m = r.number("x_m", Range::closed(-1e4, 1e4));
  o.y_m = r.number("y_m", Range::closed(-1e4, 1e4));
  o.width_m = r.number("width_m", Range::open_closed(0.0, 1e3));
  if (o.shape == Obstacle::Shape::kBox) {
    o.length_m = r.number_or("length_m", o.width_m, Range::open_closed(0.0, 1e4));
  } else {
    o.length_m = o.width_m;  // length_m is left unread: a circle with it is rejected by finish()
  }
  o.vx_mps = r.number_or("vx_mps", 0.0, Range::closed(-20.0, 20.0));
  o.vy_mps = r.number_or("vy_mps", 0.0, Range::closed(-20.0, 20.0));
  o.appear_s = r.number_or("appear_s", 0.0, Range::closed(0.0, 1e7));
  if (r.has("disappear_s")) {
    o.disappear_s = r.number("disappear_s", Range::closed(0.0, 1e7));
    if (!(o.disappear_s > o.appear_s)) r.fail("disappear_s", "must be after appear_s");
  }
  if (r.has("moves_until_s")) {
    o.moves_until_s = r.number("moves_until_s", Range::closed(0.0, 1e7));
    if (o.moves_until_s < o.appear_s) r.fail("moves_until_s", "must be >= appear_s");
  }
  r.finish();
  return o;
}

// Ray o + s d (|d| = 1), s >= 0, against a circle; kInf when missed.
double ray_circle(double ox, double oy, double dx, double dy, double cx, double cy, double radius) {
  const double fx = ox - cx, fy = oy - cy;
  const double b = fx * dx + fy * dy;
  const double c = fx * fx + fy * fy - radius * radius;
  if (c <= 0.0) return 0.0;  // origin inside
  const double disc = b * b - c;
  if (disc < 0.0) return kInf;
  const double s = -b - std::sqrt(disc);
  return s >= 0.0 ? s : kInf;
}

// Ray against an axis-aligned box (slab method); kInf when missed.
double ray_box(double ox, double oy, double dx, double dy, double x0, double x1, double y0,
               double y1) {
  double s_in = -kInf, s_out = kInf;
  const double o[2] = {ox, oy}, d[2] = {dx, dy}, lo[2] = {x0, y0}, hi[2] = {x1, y1};
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < lo[a] || o[a] > hi[a]) return kInf;
      continue;
    }
    double s0 = (lo[a] - o[a]) / d[a], s1 = (hi[a] - o[a]) / d[a];
    if (s0 > s1) std::swap(s0, s1);
    s_in = std::max(s_in, s0);
    s_out = std::min(s_out, s1);
  }
  if (s_out < s_in || s_out < 0.0) return kInf;
  return std::max(s_in, 0.0);
}

// From inside the hall, the distance to the wall the ray leaves through.
double ray_hall_exit(double ox, double oy, double dx, double dy, const Hall& h) {
  if (ox < h.x_min_m || ox > h.x_max_m || oy < h.y_min_m || oy > h.y_max_m) return kInf;
  double s = kInf;
  if (dx > 1e-15) s = std::min(s, (h.x_max_m - ox) / dx);
  if (dx < -1e-15) s = std::min(s, (h.x_min_m - ox) / dx);
  if (dy > 1e-15) s = std::min(s, (h.y_max_m - oy) / dy);
  if (dy < -1e-15) s = std::min(s, (h.y_min_m - oy) / dy);
  return s;
}

}  // namespace

double Obstacle::moved_s(double t_s) const {
  return std::max(0.0, std::min(t_s, moves_until_s) - appear_s);
}

double Obstacle::x_near_at(double t_s) const {
  // Written as (face at appear_s) + velocity * time moved, so that the face
  // of a box given by its centre is exactly the face the scenario files gave
  // before they were converted to this schema.
  return (x_m - 0.5 * extent_x_m()) + vx_mps * moved_s(t_s);
}

double WorldLayout::cast_ray(double ox, double oy, double angle_rad, double t_s) const {
  const double dx = std::cos(angle_rad), dy = std::sin(angle_rad);
  double best = has_hall ? ray_hall_exit(ox, oy, dx, dy, hall) : kInf;
  for (const Obstacle& o : obstacles) {
    if (!o.present_at(t_s)) continue;
    const double cx = o.x_at(t_s), cy = o.y_at(t_s);
    const double s = o.shape == Obstacle::Shape::kCircle
                         ? ray_circle(ox, oy, dx, dy, cx, cy, 0.5 * o.width_m)
                         : ray_box(ox, oy, dx, dy, cx - 0.5 * o.length_m, cx + 0.5 * o.length_m,
                                   cy - 0.5 * o.width_m, cy + 0.5 * o.width_m);
    best = std::min(best, s);
  }
  return best;
}

namespace {
bool in_lane(const Obstacle& o, double t_s, double lane_half_width_m, double time_tolerance_s) {
  return o.present_at(t_s, time_tolerance_s) &&
         std::abs(o.y_at(t_s)) - 0.5 * o.extent_y_m() <= lane_half_width_m;  // not beside
}

/// The face of the nearest obstacle in the lane in the direction `sign` (+1:
/// towards +x, the smallest near face of those not wholly behind x_m; -1:
/// towards -x, the largest far face of those not wholly ahead); NaN if none.
double nearest_face(const std::vector<Obstacle>& obstacles, double x_m, double t_s,
                    double lane_half_width_m, double time_tolerance_s, double sign) {
  double best = std::numeric_limits<double>::quiet_NaN();
  for (const Obstacle& o : obstacles) {
    const bool counts =
        sign > 0.0 ? WorldLayout::in_lane_ahead(o, x_m, t_s, lane_half_width_m, time_tolerance_s)
                   : WorldLayout::in_lane_behind(o, x_m, t_s, lane_half_width_m, time_tolerance_s);
    if (!counts) continue;
    const double face = sign > 0.0 ? o.x_near_at(t_s) : o.x_far_at(t_s);
    if (std::isnan(best) || sign * face < sign * best) best = face;
  }
  return best;
}
}  // namespace

bool WorldLayout::in_lane_ahead(const Obstacle& o, double x_m, double t_s, double lane_half_width_m,
                                double time_tolerance_s) {
  return in_lane(o, t_s, lane_half_width_m, time_tolerance_s) &&
         o.x_far_at(t_s) > x_m;  // not wholly behind
}

bool WorldLayout::in_lane_behind(const Obstacle& o, double x_m, double t_s,
                                 double lane_half_width_m, double time_tolerance_s) {
  return in_lane(o, t_s, lane_half_width_m, time_tolerance_s) &&
         o.x_near_at(t_s) < x_m;  // not wholly ahead
}

double WorldLayout::nearest_face_ahead(double x_m, double t_s, double lane_half_width_m,
                                       double time_tolerance_s) const {
  return nearest_face(obstacles, x_m, t_s, lane_half_width_m, time_tolerance_s, +1.0);
}

double WorldLayout::nearest_face_behind(double x_m, double t_s, double lane_half_width_m,
                                        double time_tolerance_s) const {
  return nearest_face(obstacles, x_m, t_s, lane_half_width_m, time_tolerance_s, -1.0);
}

WorldLayout read_world_layout(config::MapReader& r) {
  WorldLayout c;
  if (r.has("hall")) {
    auto h = r.map("hall");
    c.has_hall = true;
    c.hall.x_min_m = h.number("x_min_m", Range::closed(-1e4, 1e4));
    c.hall.x_max_m = h.number("x_max_m", Range::closed(-1e4, 1e4));
    c.hall.y_min_m = h.number("y_min_m", Range::closed(-1e4, 1e4));
    c.hall.y_max_m = h.number("y_max_m", Range::closed(-1e4, 1e4));
    if (!(c.hall.x_max_m > c.hall.x_min_m)) h.fail("x_max_m", "must be greater than x_min_m");
    if (!(c.hall.y_max_m > c.hall.y_min_m)) h.fail("y_max_m", "must be greater than y_min_m");
    h.finish();
  }
  if (r.has("obstacles")) {
    for (auto& o : r.maps("obstacles")) c.obstacles.push_back(read_obstacle(o));
  }
  return c;
}

const char* to_string(Obstacle::Shape shape) {
  return shape == Obstacle::Shape::kBox ? "box" : "circle";
}

}  // namespace craned::world
