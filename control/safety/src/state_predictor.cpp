#include "craned/safety/state_predictor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace craned::safety {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// Linear interpolation weight along one axis: cell [i, i+1] and fraction f.
// Outside [0, n-1] the edge cell is used with f < 0 or f > 1 (extrapolation).
struct Axis {
  int i = 0;
  double f = 0.0;
  bool outside = false;
};

Axis locate(double u, int n) {
  Axis a;
  if (n < 2) return a;
  a.i = std::clamp(static_cast<int>(std::floor(u)), 0, n - 2);
  a.f = u - a.i;
  a.outside = u < 0.0 || u > n - 1;
  return a;
}

}  // namespace

double StatePredictor::node_v(int iv) const {
  return -v_max_mps_ + 2.0 * v_max_mps_ * iv / (spec_.v_nodes - 1);
}
double StatePredictor::node_amplitude(int ir) const {
  return spec_.amplitude_max_rad * ir / (spec_.amplitude_nodes - 1);
}
double StatePredictor::node_phase(int iphi) const {
  return kTwoPi * iphi / spec_.phase_nodes;
}

State StatePredictor::node_state(int iv, int ir, int iphi) const {
  const double r = node_amplitude(ir), phi = node_phase(iphi);
  return make_state(0.0, node_v(iv), r * std::cos(phi), r * std::sin(phi) / sqrt_l_over_g_);
}

std::size_t StatePredictor::index(int iv, int ir, int iphi) const {
  return (static_cast<std::size_t>(iv) * static_cast<std::size_t>(spec_.amplitude_nodes) +
          static_cast<std::size_t>(ir)) *
             static_cast<std::size_t>(spec_.phase_nodes) +
         static_cast<std::size_t>(iphi);
}

void StatePredictor::check() const {
  if (spec_.v_nodes < 2 || spec_.amplitude_nodes < 2 || spec_.phase_nodes < 3) {
    throw std::invalid_argument(
        "state grid needs >= 2 speed nodes, >= 2 amplitude nodes and >= 3 phase nodes");
  }
  if (!(v_max_mps_ > 0.0) || !(spec_.amplitude_max_rad > 0.0) || !(sqrt_l_over_g_ > 0.0)) {
    throw std::invalid_argument("state grid: v_max and the amplitude range must be > 0");
  }
  const std::size_t n =
      static_cast<std::size_t>(spec_.v_nodes * spec_.amplitude_nodes * spec_.phase_nodes);
  if (reach_.size() != n || stop_.size() != n) {
    throw std::invalid_argument("state grid: expected " + std::to_string(n) +
                                " node values (speed x amplitude x phase), got " +
                                std::to_string(reach_.size()) + " reach and " +
                                std::to_string(stop_.size()) + " stop-time values");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(reach_[i]) || !std::isfinite(stop_[i])) {
      throw std::invalid_argument("state grid: node " + std::to_string(i) + " is not finite");
    }
  }
  if (!(margin_m_ >= 0.0) || !(stop_margin_s_ >= 0.0)) {
    throw std::invalid_argument("state grid: margins must be >= 0");
  }
}

StatePrediction StatePredictor::interpolate(double v_mps, double theta_rad,
                                            double theta_dot_radps) const {
  const double omega = sqrt_l_over_g_ * theta_dot_radps;  // scaled swing rate, rad
  const double r = std::hypot(theta_rad, omega);
  double phi = std::atan2(omega, theta_rad);
  if (phi < 0.0) phi += kTwoPi;

  const Axis av =
      locate((v_mps + v_max_mps_) / (2.0 * v_max_mps_) * (spec_.v_nodes - 1), spec_.v_nodes);
  const Axis ar =
      locate(r / spec_.amplitude_max_rad * (spec_.amplitude_nodes - 1), spec_.amplitude_nodes);
  const double uphi = phi / kTwoPi * spec_.phase_nodes;
  const int ip0 = std::clamp(static_cast<int>(std::floor(uphi)), 0, spec_.phase_nodes - 1);
  const int ip1 = (ip0 + 1) % spec_.phase_nodes;
  const double fp = std::clamp(uphi - ip0, 0.0, 1.0);

  // Trilinear with the given fractions.
  auto blend = [&](const std::vector<double>& nodes, double fv, double fr) {
    double acc = 0.0;
    for (int dv = 0; dv < 2; ++dv) {
      for (int dr = 0; dr < 2; ++dr) {
        const double wvr = (dv ? fv : 1.0 - fv) * (dr ? fr : 1.0 - fr);
        acc += wvr * ((1.0 - fp) * nodes[index(av.i + dv, ar.i + dr, ip0)] +
                      fp * nodes[index(av.i + dv, ar.i + dr, ip1)]);
      }
    }
    return acc;
  };
  StatePrediction out;
  out.in_envelope = !av.outside && !ar.outside;
  const double fv_in = std::clamp(av.f, 0.0, 1.0), fr_in = std::clamp(ar.f, 0.0, 1.0);
  out.reach_m = blend(reach_, fv_in, fr_in);
  out.stop_time_s = blend(stop_, fv_in, fr_in);
  if (!out.in_envelope) {
    // Linear extrapolation from the edge cell, never below the edge value.
    out.reach_m = std::max(out.reach_m, blend(reach_, av.f, ar.f));
    out.stop_time_s = std::max(out.stop_time_s, blend(stop_, av.f, ar.f));
  }
  return out;
}

StatePrediction StatePredictor::predict(double v_mps, double theta_rad,
                                        double theta_dot_radps) const {
  StatePrediction p = interpolate(v_mps, theta_rad, theta_dot_radps);
  p.reach_m = std::max(0.0, p.reach_m) + margin_m_;
  p.stop_time_s = std::max(0.0, p.stop_time_s) + stop_margin_s_;
  return p;
}

StatePredictor StatePredictor::from_parts(double v_max_mps, double rope_length_m,
                                          double gravity_mps2, StateGridSpec spec,
                                          std::vector<double> reach_m,
                                          std::vector<double> stop_time_s, double margin_m,
                                          double stop_margin_s, double calibration_max_error_m) {
  StatePredictor sp;
  sp.spec_ = spec;
  sp.v_max_mps_ = v_max_mps;
  sp.sqrt_l_over_g_ = std::sqrt(rope_length_m / gravity_mps2);
  sp.reach_ = std::move(reach_m);
  sp.stop_ = std::move(stop_time_s);
  sp.margin_m_ = margin_m;
  sp.stop_margin_s_ = stop_margin_s;
  sp.calibration_max_error_m_ = calibration_max_error_m;
  sp.check();
  return sp;
}

}  // namespace craned::safety
