// SafeDistanceModel: least-squares fit, conservative margin, monotonicity.
#include "craned/safety/safe_distance_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "craned/safety/offline/model_fitting.hpp"

using craned::safety::PolynomialSpec;
using craned::safety::SafeDistanceModel;
using craned::safety::VelocitySample;

namespace {

std::vector<VelocitySample> samples_of(double a1, double a2, double a3, int n, double vmax) {
  std::vector<VelocitySample> out;
  for (int i = 0; i < n; ++i) {
    VelocitySample s;
    s.v_mps = vmax * i / (n - 1);
    s.payload_reach_m = a1 * s.v_mps + a2 * s.v_mps * s.v_mps + a3 * s.v_mps * s.v_mps * s.v_mps;
    out.push_back(s);
  }
  return out;
}

}  // namespace

TEST(SafeDistanceModel, RecoversAKnownCubicThroughTheOrigin) {
  // The paper's real-crane fit (Table 1): x_d = 21.68 v^3 - 4.87 v^2 + 1.06 v.
  const auto m = fit_safe_distance_model(samples_of(1.06, -4.87, 21.68, 16, 0.3), PolynomialSpec{});
  ASSERT_EQ(m.coefficients().size(), 3u);
  EXPECT_NEAR(m.coefficients()[0], 1.06, 1e-9);
  EXPECT_NEAR(m.coefficients()[1], -4.87, 1e-8);
  EXPECT_NEAR(m.coefficients()[2], 21.68, 1e-7);
  EXPECT_LT(m.rms_m(), 1e-12);
  EXPECT_LT(m.margin_m(), 1e-12);
  EXPECT_DOUBLE_EQ(m.fitted(0.0), 0.0);
}

TEST(SafeDistanceModel, RecoversAPolynomialWithAConstantTerm) {
  auto samples = samples_of(2.0, 1.0, 0.0, 10, 0.3);
  for (auto& s : samples) s.payload_reach_m += 0.05;
  const auto m = fit_safe_distance_model(samples, PolynomialSpec{2, false});
  ASSERT_EQ(m.coefficients().size(), 3u);
  EXPECT_NEAR(m.coefficients()[0], 0.05, 1e-9);
  EXPECT_NEAR(m.coefficients()[1], 2.0, 1e-8);
  EXPECT_NEAR(m.coefficients()[2], 1.0, 1e-7);
}

TEST(SafeDistanceModel, MarginCoversEverySampleOfTable1) {
  // The paper's Table 1 (real crane): noisy, not a polynomial.
  const double v[] = {0, 0.08, 0.10, 0.12, 0.15, 0.17, 0.20, 0.23, 0.25, 0.27, 0.28, 0.30};
  const double d[] = {0,        0.051142, 0.057208, 0.102379, 0.119768, 0.157508,
                      0.226850, 0.253211, 0.244853, 0.361999, 0.416513, 0.487209};
  std::vector<VelocitySample> samples;
  for (int i = 0; i < 12; ++i) {
    VelocitySample s;
    s.v_mps = v[i];
    s.payload_reach_m = d[i];
    samples.push_back(s);
  }
  const auto m = fit_safe_distance_model(samples, PolynomialSpec{});
  // The paper reports 21.68 v^3 - 4.87 v^2 + 1.06 v for these samples; least
  // squares cannot fit them worse than those rounded coefficients do.
  double paper_sum2 = 0.0, ours_sum2 = 0.0;
  for (const auto& s : samples) {
    const double v3 = s.v_mps * s.v_mps * s.v_mps, v2 = s.v_mps * s.v_mps;
    const double paper = 21.68 * v3 - 4.87 * v2 + 1.06 * s.v_mps;
    paper_sum2 += (s.payload_reach_m - paper) * (s.payload_reach_m - paper);
    ours_sum2 += (s.payload_reach_m - m.fitted(s.v_mps)) * (s.payload_reach_m - m.fitted(s.v_mps));
  }
  EXPECT_LE(ours_sum2, paper_sum2);
  EXPECT_NEAR(m.coefficients()[2], 21.68, 2.0);
  EXPECT_NEAR(m.coefficients()[1], -4.87, 1.0);
  EXPECT_NEAR(m.coefficients()[0], 1.06, 0.1);
  std::printf("Table 1 fit: %.4f v + %.4f v^2 + %.4f v^3, rms %.4f m, margin %.4f m\n",
              m.coefficients()[0], m.coefficients()[1], m.coefficients()[2], m.rms_m(),
              m.margin_m());
  EXPECT_GT(m.margin_m(), 0.0);
  for (const auto& s : samples)
    EXPECT_GE(m.predict(s.v_mps), s.payload_reach_m) << "v = " << s.v_mps;
  double worst = 0.0;
  for (const auto& s : samples) worst = std::max(worst, s.payload_reach_m - m.fitted(s.v_mps));
  EXPECT_DOUBLE_EQ(m.margin_m(), worst);
}

TEST(SafeDistanceModel, PredictionIsMonotoneAndContinuesAboveVmax) {
  const auto m = fit_safe_distance_model(samples_of(1.06, -4.87, 21.68, 12, 0.3), PolynomialSpec{});
  EXPECT_TRUE(m.fit_is_monotone());
  double previous = m.predict(0.0);
  for (int i = 1; i <= 600; ++i) {
    const double v = 0.6 * i / 600.0;
    EXPECT_GE(m.predict(v), previous) << "v = " << v;
    previous = m.predict(v);
  }
  EXPECT_DOUBLE_EQ(m.predict(-0.2), m.predict(0.2));  // in |v|
  EXPECT_GT(m.predict(0.4), m.predict(0.3));
}

TEST(SafeDistanceModel, ADippingFitIsPredictedByItsRunningMaximum) {
  // Samples whose cubic fit through the origin has a negative linear term and
  // a hump: the fit falls on parts of [0, v_max], the prediction must not.
  std::vector<VelocitySample> samples;
  const double v[] = {0.0,   0.025, 0.05,  0.075, 0.10,  0.125, 0.15,
                      0.175, 0.20,  0.225, 0.25,  0.275, 0.30};
  const double d[] = {0.0,   0.002, 0.010, 0.022, 0.039, 0.059, 0.151,
                      0.190, 0.218, 0.248, 0.280, 0.313, 0.446};
  for (int i = 0; i < 13; ++i) {
    VelocitySample s;
    s.v_mps = v[i];
    s.payload_reach_m = d[i];
    samples.push_back(s);
  }
  const auto m = fit_safe_distance_model(samples, PolynomialSpec{});
  ASSERT_LT(m.coefficients()[0], 0.0) << "the example should dip near 0";
  EXPECT_FALSE(m.fit_is_monotone());
  double previous = m.predict(0.0), worst_drop = 0.0;
  for (int i = 1; i <= 3000; ++i) {
    const double speed = 0.3 * i / 3000.0;
    EXPECT_GE(m.predict(speed), m.fitted(speed) + m.margin_m() - 1e-12);
    worst_drop = std::max(worst_drop, previous - m.predict(speed));
    previous = m.predict(speed);
  }
  EXPECT_LE(worst_drop, 0.0);
  for (const auto& s : samples) EXPECT_GE(m.predict(s.v_mps), s.payload_reach_m);
}

TEST(SafeDistanceModel, RefusesTooFewOrRepeatedSamples) {
  auto samples = samples_of(1.0, 0.0, 1.0, 2, 0.3);
  EXPECT_THROW(fit_safe_distance_model(samples, PolynomialSpec{3, true}), std::invalid_argument);
  samples = samples_of(1.0, 0.0, 1.0, 6, 0.3);
  samples[3].v_mps = samples[2].v_mps;
  EXPECT_THROW(fit_safe_distance_model(samples, PolynomialSpec{}), std::invalid_argument);
}

TEST(SafeDistanceModel, FromPartsRefusesAMarginThatDoesNotCoverTheSamples) {
  auto samples = samples_of(1.0, 0.0, 1.0, 6, 0.3);
  samples[4].payload_reach_m += 0.01;
  const auto fitted = fit_safe_distance_model(samples, PolynomialSpec{});
  EXPECT_NO_THROW(SafeDistanceModel::from_parts(samples, PolynomialSpec{}, fitted.coefficients(),
                                                fitted.margin_m()));
  EXPECT_THROW(SafeDistanceModel::from_parts(samples, PolynomialSpec{}, fitted.coefficients(),
                                             0.5 * fitted.margin_m()),
               std::invalid_argument);
}
