#include "craned/safety/safe_distance_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace craned::safety {
namespace {

// Values read back from a file are rounded; accept that much.
constexpr double kStoredTolerance_m = 1e-9;
// Grid step for the monotonicity check.
constexpr double kMonotoneStep_mps = 1e-4;

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

void check_velocity_samples(const std::vector<VelocitySample>& samples,
                            const PolynomialSpec& spec) {
  if (spec.degree < 1 || spec.degree > 6) {
    throw std::invalid_argument("polynomial degree must be in [1, 6], got " +
                                std::to_string(spec.degree));
  }
  const std::size_t unknowns =
      static_cast<std::size_t>(spec.degree) + (spec.through_origin ? 0 : 1);
  if (samples.size() < unknowns) {
    throw std::invalid_argument("need at least " + std::to_string(unknowns) +
                                " samples for a degree-" + std::to_string(spec.degree) +
                                " fit, got " + std::to_string(samples.size()));
  }
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const VelocitySample& s = samples[i];
    if (!std::isfinite(s.v_mps) || s.v_mps < 0.0 || !std::isfinite(s.payload_reach_m)) {
      throw std::invalid_argument("sample " + std::to_string(i) +
                                  ": speed must be finite and >= 0 and reach finite, got v = " +
                                  num(s.v_mps) + ", reach = " + num(s.payload_reach_m));
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (std::abs(samples[j].v_mps - s.v_mps) < 1e-12) {
        throw std::invalid_argument("samples " + std::to_string(j) + " and " + std::to_string(i) +
                                    " have the same speed " + num(s.v_mps));
      }
    }
  }
}

double SafeDistanceModel::polynomial(double v) const {
  // Horner on ascending coefficients; through the origin the first is a1.
  double acc = 0.0;
  for (std::size_t i = coeff_.size(); i-- > 0;) acc = acc * v + coeff_[i];
  return spec_.through_origin ? acc * v : acc;
}

double SafeDistanceModel::derivative(double v) const {
  // d/dv of sum c_i v^(i + offset).
  const int offset = spec_.through_origin ? 1 : 0;
  double acc = 0.0;
  for (std::size_t i = coeff_.size(); i-- > 0;) {
    const int power = static_cast<int>(i) + offset;
    if (power == 0) continue;
    acc += power * coeff_[i] * std::pow(v, power - 1);
  }
  return acc;
}

SafeDistanceModel SafeDistanceModel::from_parts(std::vector<VelocitySample> samples,
                                                PolynomialSpec spec,
                                                std::vector<double> coefficients, double margin_m) {
  check_velocity_samples(samples, spec);
  const std::size_t unknowns =
      static_cast<std::size_t>(spec.degree) + (spec.through_origin ? 0 : 1);
  if (coefficients.size() != unknowns) {
    throw std::invalid_argument("a degree-" + std::to_string(spec.degree) + " polynomial" +
                                (spec.through_origin ? " through the origin" : "") + " has " +
                                std::to_string(unknowns) + " coefficients, got " +
                                std::to_string(coefficients.size()));
  }
  if (!std::isfinite(margin_m) || margin_m < 0.0) {
    throw std::invalid_argument("margin must be >= 0, got " + num(margin_m));
  }
  SafeDistanceModel m;
  m.samples_ = std::move(samples);
  m.spec_ = spec;
  m.coeff_ = std::move(coefficients);
  m.margin_m_ = margin_m;
  for (const VelocitySample& s : m.samples_) {
    const double shortfall = s.payload_reach_m - m.polynomial(s.v_mps);
    if (shortfall > margin_m + kStoredTolerance_m) {
      throw std::invalid_argument("margin " + num(margin_m) +
                                  " m does not cover the sample at v = " + num(s.v_mps) +
                                  " m/s (needs " + num(shortfall) + " m)");
    }
  }
  m.finish_checks();
  return m;
}

void SafeDistanceModel::finish_checks() {
  v_max_mps_ = 0.0;
  double sum2 = 0.0;
  max_residual_m_ = 0.0;
  for (const VelocitySample& s : samples_) {
    v_max_mps_ = std::max(v_max_mps_, s.v_mps);
    const double r = s.payload_reach_m - polynomial(s.v_mps);
    sum2 += r * r;
    max_residual_m_ = std::max(max_residual_m_, std::abs(r));
  }
  rms_m_ = std::sqrt(sum2 / static_cast<double>(samples_.size()));
  if (!(v_max_mps_ > 0.0)) throw std::invalid_argument("the samples need a speed > 0");
  // Local maxima of the fit on [0, v_max]: where the grid turns from rising to
  // falling, refined by bisection on the sign of the derivative.
  peak_count_ = 0;
  const int steps = static_cast<int>(std::ceil(v_max_mps_ / kMonotoneStep_mps));
  double previous = polynomial(0.0);
  bool rising = derivative(0.0) >= 0.0;
  for (int i = 1; i <= steps && peak_count_ < kMaxPeaks; ++i) {
    const double v = std::min(v_max_mps_, i * kMonotoneStep_mps);
    const double value = polynomial(v);
    if (value < previous && rising) {
      double lo = std::max(0.0, v - 2.0 * kMonotoneStep_mps), hi = v;  // f' > 0 at lo, < 0 at hi
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        (derivative(mid) > 0.0 ? lo : hi) = mid;
      }
      peak_v_[peak_count_] = 0.5 * (lo + hi);
      peak_value_[peak_count_] = std::max(polynomial(peak_v_[peak_count_]), previous);
      ++peak_count_;
    } else if (i == 1 && value < previous) {
      // Falling from v = 0: the value at 0 is the first maximum.
      peak_v_[peak_count_] = 0.0;
      peak_value_[peak_count_] = polynomial(0.0);
      ++peak_count_;
    }
    rising = value >= previous;
    previous = value;
  }
  slope_at_vmax_ = std::max(0.0, derivative(v_max_mps_));
}

double SafeDistanceModel::fitted(double v_mps) const {
  return polynomial(v_mps);
}

double SafeDistanceModel::predict(double v_mps) const {
  const double v = std::abs(v_mps);
  const double u = std::min(v, v_max_mps_);
  double running_max = polynomial(u);
  for (int i = 0; i < peak_count_; ++i) {
    if (peak_v_[i] <= u) running_max = std::max(running_max, peak_value_[i]);
  }
  const double beyond = v > v_max_mps_ ? slope_at_vmax_ * (v - v_max_mps_) : 0.0;
  return std::max(0.0, running_max) + beyond + margin_m_;
}

}  // namespace craned::safety
