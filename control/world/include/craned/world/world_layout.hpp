// What is in the crane hall and where: walls and obstacles, with their motion
// and when they are there. ONE schema and ONE implementation for every
// simulation of craned: the sim drivers' SimWorld (craned/drivers/sim/world.hpp)
// ray-casts it for the simulated lidar, crane-scenario's ideal lidar measures
// the nearest face in the payload's lane from it, and sick-sim ray-casts it
// for its CoLa A telegrams. A world file is any YAML file with a `world:`
// mapping; these are its layout keys (SimWorld adds tick_s, history_s and
// initial_state):
//
//   world:
//     hall:                  # optional walls all round; a beam inside the hall always ends on one
//       x_min_m: -2.0
//       x_max_m: 10.0
//       y_min_m: -3.0
//       y_max_m: 3.0
//     obstacles:             # optional list
//       - name: person       # optional, for messages and plots
//         shape: box         # box | circle (a box is axis-aligned)
//         x_m: 1.4           # CENTRE at appear_s, world frame: x along the rail, y lateral
//         y_m: 0.0
//         width_m: 0.4       # circle: diameter; box: extent in y
//         length_m: 0.4      # box only: extent in x (default width_m)
//         vx_mps: 0.0        # constant velocity from appear_s on (a walking person) ...
//         vy_mps: 0.0
//         moves_until_s: 3.5 # ... until this time, standing still afterwards (optional)
//         appear_s: 0.0      # present from this time ...
//         disappear_s: 5.0   # ... until this one (optional)
//
// Times are seconds after the world's epoch (the start of the run). A box's
// face towards the crane (at smaller x) is x_m - length_m / 2: a person whose
// face is at 1.2 m in a 0.4 m box has x_m: 1.4.
//
// Threads: reading at start-up (allocates); every query is RT (pure,
// allocation-free).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "craned/config/config_reader.hpp"

namespace craned::world {

struct Obstacle {
  enum class Shape { kCircle, kBox };
  std::string name;
  Shape shape = Shape::kCircle;
  double x_m = 0.0;  ///< centre at appear_s
  double y_m = 0.0;
  double width_m = 0.4;   ///< circle: diameter; box: extent in y
  double length_m = 0.4;  ///< box: extent in x (a circle: its diameter)
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double appear_s = 0.0;
  double disappear_s = std::numeric_limits<double>::infinity();
  double moves_until_s = std::numeric_limits<double>::infinity();

  /// Present at t; `tolerance_s` lets a caller whose times are inexact by
  /// rounding (a grid k T) see an obstacle that appears at exactly t.
  bool present_at(double t_s, double tolerance_s = 0.0) const {
    return t_s + tolerance_s >= appear_s && t_s < disappear_s;
  }
  /// Seconds it has moved by t (0 before appear_s, frozen after moves_until_s).
  double moved_s(double t_s) const;
  double x_at(double t_s) const { return x_m + vx_mps * moved_s(t_s); }
  double y_at(double t_s) const { return y_m + vy_mps * moved_s(t_s); }
  /// Its extent along x at t: the face towards -x (the near face for a crane
  /// coming from smaller x) and the one towards +x.
  double x_near_at(double t_s) const;
  double x_far_at(double t_s) const { return x_near_at(t_s) + extent_x_m(); }
  double extent_x_m() const { return shape == Shape::kBox ? length_m : width_m; }
  double extent_y_m() const { return width_m; }
};

/// Walls of the hall: an axis-aligned rectangle the crane is inside.
struct Hall {
  double x_min_m = 0.0, x_max_m = 0.0, y_min_m = 0.0, y_max_m = 0.0;
};

struct WorldLayout {
  bool has_hall = false;
  Hall hall;
  std::vector<Obstacle> obstacles;

  /// RT. Distance from (ox, oy) along the direction `angle_rad` (world frame)
  /// to the first obstacle or wall present at time t_s; +inf when the ray hits
  /// nothing, 0 when the origin is inside an obstacle.
  double cast_ray(double ox_m, double oy_m, double angle_rad, double t_s) const;

  /// RT. The ideal 1-D lidar of crane-scenario: the smallest near face
  /// (x_near_at) of the obstacles present at t_s that reach into the lane
  /// |y| <= lane_half_width_m and are not wholly behind x_m (x_far_at <= x_m);
  /// NaN when there is none. Walls are not obstacles here.
  double nearest_face_ahead(double x_m, double t_s, double lane_half_width_m,
                            double time_tolerance_s = 0.0) const;
  /// RT. Whether obstacle `o` counts for nearest_face_ahead at (x_m, t_s).
  static bool in_lane_ahead(const Obstacle& o, double x_m, double t_s, double lane_half_width_m,
                            double time_tolerance_s = 0.0);
  /// RT. The same towards -x: the largest far face (x_far_at) of the
  /// obstacles present in the lane that are not wholly ahead of x_m
  /// (x_near_at >= x_m); NaN when there is none.
  double nearest_face_behind(double x_m, double t_s, double lane_half_width_m,
                             double time_tolerance_s = 0.0) const;
  /// RT. Whether obstacle `o` counts for nearest_face_behind at (x_m, t_s).
  static bool in_lane_behind(const Obstacle& o, double x_m, double t_s, double lane_half_width_m,
                             double time_tolerance_s = 0.0);
};

/// Reads `hall` and `obstacles` (both optional) from a `world:` mapping. Does
/// not call finish() on it (the caller may allow more keys); every obstacle's
/// mapping is read strictly. Throws config::ConfigError.
WorldLayout read_world_layout(config::MapReader& world_section);

const char* to_string(Obstacle::Shape shape);

}  // namespace craned::world
