// The crane's state vector and its indices, shared by the plant, the models
// and every controller. SI units: m, m/s, rad, rad/s.
#pragma once

#include <Eigen/Core>

namespace craned {

/// [x, v, theta, theta_dot]: trolley position (m), trolley velocity (m/s),
/// swing angle (rad), swing rate (rad/s). theta > 0: the payload hangs ahead
/// of the trolley (in +x); the payload is at x + l sin(theta).
using State = Eigen::Matrix<double, 4, 1>;

inline constexpr int kX = 0;
inline constexpr int kV = 1;
inline constexpr int kTheta = 2;
inline constexpr int kThetaDot = 3;
inline constexpr int kStateSize = 4;

inline State make_state(double x_m, double v_mps, double theta_rad, double theta_dot_radps) {
  State s;
  s << x_m, v_mps, theta_rad, theta_dot_radps;
  return s;
}

}  // namespace craned
