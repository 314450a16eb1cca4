#include "craned/daemon/swing_observer.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <random>

#include "craned/model/plant.hpp"

namespace craned::daemon {
namespace {

CraneParams paper_crane() {
  return CraneParams{};
}  // defaults are the paper's crane

// Drives the nonlinear plant with a force profile that makes it swing, feeds
// the observer noisy angle samples and compares its theta_dot with the truth.
struct RateErrors {
  double observer_rms = 0.0;    // rad/s, after the first 2 s
  double difference_rms = 0.0;  // the plain finite difference of the samples
};

RateErrors simulate(double noise_rad, int stale_every) {
  const CraneParams p = paper_crane();
  NonlinearPlant plant(p);
  SwingObserver obs(p, SwingObserverConfig{});
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, noise_rad);
  State s = make_state(0, 0, 0, 0);
  obs.reset(0.0);
  double previous_sample = 0.0;
  double sum_obs = 0.0, sum_diff = 0.0;
  int n = 0;
  double force = 0.0;
  for (int k = 0; k < 400; ++k) {
    const double t = k * p.period_s;
    // The force applied over the period that just ended drives the prediction.
    s = plant.step(s, force, p.period_s);
    const double sample = s(kTheta) + noise(rng);
    const bool fresh = stale_every == 0 || k % stale_every != 0;
    obs.update(force, fresh, sample);
    const double diff = (sample - previous_sample) / p.period_s;
    previous_sample = sample;
    if (t > 2.0) {
      sum_obs += std::pow(obs.theta_dot_radps() - s(kThetaDot), 2);
      sum_diff += std::pow(diff - s(kThetaDot), 2);
      ++n;
    }
    force = (k < 60) ? 8.0 : (k < 120 ? -8.0 : 0.0);
  }
  return {std::sqrt(sum_obs / n), std::sqrt(sum_diff / n)};
}

TEST(SwingObserver, GainIsStableAndNonZero) {
  SwingObserver obs(paper_crane(), SwingObserverConfig{});
  EXPECT_GT(obs.gain()(0), 0.0);
  EXPECT_LT(obs.gain()(0), 1.0);
  // Closed-loop error dynamics (I - L C) A must be stable.
  Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
  c(0, 0) = 1.0;
  const Eigen::Matrix2d closed = (Eigen::Matrix2d::Identity() - obs.gain() * c.row(0)) * obs.a();
  EXPECT_LT(closed.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
}

TEST(SwingObserver, TracksTheSwingRateOfTheNonlinearPlantWithoutNoise) {
  const RateErrors r = simulate(0.0, 0);
  EXPECT_LT(r.observer_rms, 1e-3);  // swing rates here are ~0.05 rad/s
}

TEST(SwingObserver, BeatsTheFiniteDifferenceUnderEncoderNoise) {
  const RateErrors r = simulate(2e-4, 0);
  EXPECT_LT(r.observer_rms, 0.5 * r.difference_rms);
  EXPECT_LT(r.observer_rms, 3e-3);
}

TEST(SwingObserver, StaleSamplesArePredictedThrough) {
  const RateErrors r = simulate(2e-4, 4);  // every 4th sample missing
  EXPECT_LT(r.observer_rms, 4e-3);
}

TEST(SwingObserver, PredictionOnlyFollowsTheLinearModel) {
  const CraneParams p = paper_crane();
  SwingObserver obs(p, SwingObserverConfig{});
  obs.reset(0.01, 0.0);
  // Free swing: after half a period of the pendulum the angle has reversed.
  const double half_period_s = std::numbers::pi / p.swing_frequency_radps();
  const int steps = static_cast<int>(std::lround(half_period_s / p.period_s));
  for (int i = 0; i < steps; ++i) obs.update(0.0, false, 0.0);
  EXPECT_NEAR(obs.theta_rad(), -0.01, 1e-3);
}

TEST(SwingObserver, PredictingOverAnyStepAgreesWithOnePeriod) {
  const CraneParams p = paper_crane();
  SwingObserver whole(p, SwingObserverConfig{});
  SwingObserver pieces(p, SwingObserverConfig{});
  whole.reset(0.012, -0.01);
  pieces.reset(0.012, -0.01);
  whole.update(4.0, false, 0.0);  // one period at 4 N
  pieces.predict(0.013, 4.0);
  pieces.predict(0.037, 4.0);
  EXPECT_NEAR(pieces.theta_rad(), whole.theta_rad(), 1e-14);
  EXPECT_NEAR(pieces.theta_dot_radps(), whole.theta_dot_radps(), 1e-14);
  EXPECT_NE(whole.theta_dot_radps(), -0.01) << "the force moved it";
  // A correction after the prediction is the update with a fresh sample.
  whole.update(4.0, true, 0.0125);
  pieces.predict(0.05, 4.0);
  pieces.correct(0.0125);
  EXPECT_NEAR(pieces.theta_rad(), whole.theta_rad(), 1e-14);
  EXPECT_NEAR(pieces.theta_dot_radps(), whole.theta_dot_radps(), 1e-14);
}

}  // namespace
}  // namespace craned::daemon
