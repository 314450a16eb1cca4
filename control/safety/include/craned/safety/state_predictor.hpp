// The state-aware braking predictor (beyond the paper): braking reach and
// stop time as functions of the whole swing state (v, theta, theta_dot), not
// of the speed alone.
//
// Offline, the braking controller is run on the NONLINEAR plant from every
// node of a grid over the operating envelope
//     v in [-v_max, v_max]                                    (nv nodes)
//     swing amplitude r = sqrt(theta^2 + (l/g) theta_dot^2) in [0, r_max]  (nr)
//     swing phase phi, theta = r cos(phi), sqrt(l/g) theta_dot = r sin(phi) (nphi, periodic)
// Online the reach is interpolated (trilinear in v, r, phi) and a margin is
// added. The margin is calibrated on random states of the envelope that are
// not grid nodes (its own seed): margin = the largest (actual - interpolated)
// seen there plus a fixed extra. The claim "never optimistic" is then checked
// on a separate held-out set (crane-learn --evaluate, tests/safety).
// Outside the envelope (|v| > v_max or r > r_max) the prediction extrapolates
// linearly from the last cell (never below the edge value) and reports
// in_envelope = false: no guarantee there.
//
// Threads: from_parts() at start-up; predict() is allocation-free, O(1), and
// runs inside the real-time cycle. Learning is offline (craned_safety_offline:
// learn_state_predictor()).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "craned/model/state.hpp"

namespace craned::safety {

struct StateGridSpec {
  int v_nodes = 49;         ///< over [-v_max, v_max]
  int amplitude_nodes = 6;  ///< over [0, amplitude_max_rad]
  int phase_nodes = 16;     ///< over [0, 2 pi)
  double amplitude_max_rad = 0.015;
  int calibration_states = 500;
  std::uint64_t calibration_seed = 7;
  double margin_extra_m = 0.002;   ///< added to the calibrated reach margin
  double stop_time_extra_s = 0.1;  ///< added to the calibrated stop-time margin
};

struct StatePrediction {
  double reach_m = 0.0;      ///< conservative payload reach if braking starts now
  double stop_time_s = 0.0;  ///< conservative time to rest
  bool in_envelope = true;
};

class StatePredictor {
 public:
  StatePredictor() = default;

  /// From stored values (a loaded file, or what learn_state_predictor(),
  /// craned/safety/offline/model_fitting.hpp, computed); throws
  /// std::invalid_argument on inconsistent sizes.
  static StatePredictor from_parts(double v_max_mps, double rope_length_m, double gravity_mps2,
                                   StateGridSpec spec, std::vector<double> reach_m,
                                   std::vector<double> stop_time_s, double margin_m,
                                   double stop_margin_s, double calibration_max_error_m);

  /// Allocation-free.
  StatePrediction predict(double v_mps, double theta_rad, double theta_dot_radps) const;
  /// Interpolated grid values without margins.
  StatePrediction interpolate(double v_mps, double theta_rad, double theta_dot_radps) const;

  const StateGridSpec& spec() const { return spec_; }
  double v_max_mps() const { return v_max_mps_; }
  double margin_m() const { return margin_m_; }
  double stop_margin_s() const { return stop_margin_s_; }
  /// Largest (actual - interpolated) on the calibration set, before the extra.
  double calibration_max_error_m() const { return calibration_max_error_m_; }
  /// Where node (iv, ir, iphi) is in reach_nodes() and stop_time_nodes():
  /// (iv * nr + ir) * nphi + iphi.
  std::size_t node_index(int iv, int ir, int iphi) const { return index(iv, ir, iphi); }
  /// Node values, index (iv * nr + ir) * nphi + iphi.
  const std::vector<double>& reach_nodes() const { return reach_; }
  const std::vector<double>& stop_time_nodes() const { return stop_; }

  double node_v(int iv) const;
  double node_amplitude(int ir) const;
  double node_phase(int iphi) const;
  /// The state of a grid node (x = 0).
  State node_state(int iv, int ir, int iphi) const;

 private:
  std::size_t index(int iv, int ir, int iphi) const;
  void check() const;

  StateGridSpec spec_;
  double v_max_mps_ = 0.0;
  double sqrt_l_over_g_ = 0.0;
  std::vector<double> reach_;
  std::vector<double> stop_;
  double margin_m_ = 0.0;
  double stop_margin_s_ = 0.0;
  double calibration_max_error_m_ = 0.0;
};

}  // namespace craned::safety
