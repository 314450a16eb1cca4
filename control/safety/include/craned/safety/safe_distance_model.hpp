// The paper's safe-distance model (section 4.1): a polynomial x_d(v) fitted by
// least squares to braking samples, made conservative by a margin.
//
// What predict() guarantees (tested in tests/safety):
//   * predict(v_k) >= every sample's payload reach it was fitted on
//     (margin = max over the samples of (sample - fit), >= 0);
//   * predict() is non-decreasing in |v|: it is the running maximum of the
//     fit, max over u in [0, |v|] of fit(u), plus the margin (where the least-
//     squares polynomial dips, e.g. a negative linear term, it stays flat);
//   * above v_max (the fastest sample) it continues linearly with the slope
//     at v_max, never downwards.
// Nothing is guaranteed between samples beyond that: the margin is the
// largest shortfall at the samples, not a bound for unseen states (the
// state-aware predictor, state_predictor.hpp, is the one that is evaluated
// for that).
//
// Threads: from_parts() at start-up; predict() is allocation-free and may run
// inside the real-time cycle. Fitting is offline (craned_safety_offline).
#pragma once

#include <vector>

namespace craned::safety {

/// One braking run of the offline learning (a row of the paper's Table 1).
struct VelocitySample {
  double v_mps = 0.0;               ///< trolley speed at the braking decision
  double trolley_distance_m = 0.0;  ///< trolley travel from decision to rest
  double payload_reach_m = 0.0;     ///< max(x + l sin theta) - its value at the decision
  double stop_time_s = 0.0;         ///< decision to rest
  double max_swing_rad = 0.0;       ///< largest |theta| while braking
  double theta_rad = 0.0;           ///< swing angle at the braking decision
  double theta_dot_radps = 0.0;     ///< swing rate at the braking decision
  double reversal_mps = 0.0;        ///< largest speed against the direction of travel while braking
};

struct PolynomialSpec {
  int degree = 3;              ///< 1..6
  bool through_origin = true;  ///< no constant term (x_d(0) = 0), as the paper
};

/// Throws std::invalid_argument when the degree is outside [1, 6], there are
/// fewer samples than coefficients, or a speed is negative, repeated or not
/// finite (or a reach not finite).
void check_velocity_samples(const std::vector<VelocitySample>& samples, const PolynomialSpec& spec);

class SafeDistanceModel {
 public:
  SafeDistanceModel() = default;

  /// Builds from stored values (a loaded file, or the least-squares fit of
  /// fit_safe_distance_model(), craned/safety/offline/model_fitting.hpp);
  /// checks the samples (check_velocity_samples) and that the margin covers
  /// every sample; throws std::invalid_argument.
  static SafeDistanceModel from_parts(std::vector<VelocitySample> samples, PolynomialSpec spec,
                                      std::vector<double> coefficients, double margin_m);

  /// The fitted polynomial (no margin) at speed v >= 0.
  double fitted(double v_mps) const;
  /// Conservative braking reach (m) for speed |v|: the running maximum of the
  /// fit plus the margin, non-decreasing.
  double predict(double v_mps) const;
  /// Whether the fit itself is non-decreasing on [0, v_max] (no flat part).
  bool fit_is_monotone() const { return peak_count_ == 0; }

  const std::vector<VelocitySample>& samples() const { return samples_; }
  /// Coefficients in ascending powers: through the origin [a1, a2, ...],
  /// otherwise [a0, a1, ...].
  const std::vector<double>& coefficients() const { return coeff_; }
  const PolynomialSpec& spec() const { return spec_; }
  double rms_m() const { return rms_m_; }
  /// Largest |sample - fit|.
  double max_residual_m() const { return max_residual_m_; }
  double margin_m() const { return margin_m_; }
  double v_max_mps() const { return v_max_mps_; }

 private:
  void finish_checks();  // residuals, local maxima of the fit
  double polynomial(double v) const;
  double derivative(double v) const;

  std::vector<VelocitySample> samples_;
  PolynomialSpec spec_;
  std::vector<double> coeff_;
  double rms_m_ = 0.0;
  double max_residual_m_ = 0.0;
  double margin_m_ = 0.0;
  double v_max_mps_ = 0.0;
  double slope_at_vmax_ = 0.0;
  // Local maxima of the fit on [0, v_max] (speed, value): at most degree - 1.
  static constexpr int kMaxPeaks = 6;
  double peak_v_[kMaxPeaks] = {};
  double peak_value_[kMaxPeaks] = {};
  int peak_count_ = 0;
};

}  // namespace craned::safety
