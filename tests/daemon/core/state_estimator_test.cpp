// The StateEstimator: never predicts across a gap, bounded time steps, no
// NaN from a bad sample or force, and a validity that says when the estimate
// may be controlled on.
#include "craned/daemon/state_estimator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "craned/model/plant.hpp"

namespace craned::daemon {
namespace {

constexpr TimeNs kMs = 1'000'000;
constexpr TimeNs kPeriod = 50 * kMs;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

drivers::SwingSample swing_sample(TimeNs stamp, double theta, std::uint32_t seq) {
  drivers::SwingSample s;
  s.header = {stamp, seq, true};
  s.theta_rad = theta;
  return s;
}

drivers::DriveFeedback drive_sample(TimeNs stamp, double x, double v, std::uint32_t seq) {
  drivers::DriveFeedback d;
  d.header = {stamp, seq, true};
  d.position_m = x;
  d.velocity_mps = v;
  d.state = drivers::DriveState::kEnabled;
  return d;
}

bool finite(const State& s) {
  return s.allFinite();
}

/// The nonlinear plant, swinging, sampled every period by the estimator;
/// `run` steps it and feeds the estimator (or not, for a gap).
struct Rig {
  CraneParams crane;
  NonlinearPlant plant{crane};
  StateEstimator est{crane, SwingObserverConfig{}, DelayCompensationConfig{},
                     StateEstimatorLimits::from_staleness(0.05, FreshnessLimits{60 * kMs, 3},
                                                          FreshnessLimits{60 * kMs, 3})};
  State truth = make_state(0.0, 0.2, 0.01, -0.02);
  State sampled = truth;  // the truth at the last cycle (what the estimate is of)
  TimeNs now = 0;
  std::uint32_t seq = 0;
  double force_n = 3.0;

  void advance() {
    truth = plant.step(truth, force_n, 0.05);
    now += kPeriod;
  }
  void cycle() {
    ++seq;
    est.update(now, swing_sample(now, truth(kTheta), seq), true,
               drive_sample(now, truth(kX), truth(kV), seq), true);
    est.record_force(now, force_n);
    sampled = truth;
    advance();
  }
  void gap(TimeNs length) {
    const TimeNs end = now + length;
    while (now < end) advance();  // the plant moves on, the estimator hears nothing
  }
};

TEST(StateEstimatorLimits, ComeFromTheStalenessLimitsAndNeverExceedOneSecond) {
  const auto l = StateEstimatorLimits::from_staleness(0.05, FreshnessLimits{60 * kMs, 3},
                                                      FreshnessLimits{100 * kMs, 2});
  EXPECT_EQ(l.swing_max_gap_ns, 4 * kPeriod + 60 * kMs);
  EXPECT_EQ(l.drive_max_gap_ns, 3 * kPeriod + 100 * kMs);
  const auto capped = StateEstimatorLimits::from_staleness(0.05, FreshnessLimits{900 * kMs, 50},
                                                           FreshnessLimits{60 * kMs, 3});
  EXPECT_EQ(capped.swing_max_gap_ns, drivers::from_seconds(kMaxPredictionStep_s));
  StateEstimatorLimits bad;
  bad.swing_max_gap_ns = 2 * drivers::kNsPerSecond;
  EXPECT_THROW(StateEstimator(CraneParams{}, SwingObserverConfig{}, DelayCompensationConfig{}, bad),
               std::invalid_argument);
}

TEST(StateEstimator, IsInvalidUntilBothStreamsDelivered) {
  Rig rig;
  EXPECT_FALSE(rig.est.valid());
  rig.est.update(0, swing_sample(0, 0.01, 1), true, drive_sample(0, 0, 0, 1), false);
  EXPECT_FALSE(rig.est.valid()) << "no drive sample yet";
  rig.est.update(kPeriod, swing_sample(kPeriod, 0.01, 2), true, drive_sample(kPeriod, 0, 0, 2),
                 true);
  EXPECT_TRUE(rig.est.valid());
}

/// A gap of `length` with nothing delivered, then the samples again: the
/// estimate is re-initialised from the fresh samples, finite, and follows
/// the truth again.
void expect_reinitialised_after(TimeNs length) {
  Rig rig;
  for (int i = 0; i < 40; ++i) rig.cycle();
  ASSERT_TRUE(rig.est.valid());
  ASSERT_EQ(rig.est.reinitialisations(), 0u);
  rig.gap(length);
  // The first cycle after the gap.
  const double sample = rig.truth(kTheta);
  const double x_sample = rig.truth(kX);
  rig.cycle();
  const State after = rig.est.state();
  ASSERT_TRUE(finite(after)) << after.transpose();
  EXPECT_EQ(rig.est.reinitialisations(), 1u);
  EXPECT_TRUE(rig.est.valid());
  // theta from the fresh sample, theta_dot restarted at 0 as at start-up,
  // x from the fresh drive sample.
  EXPECT_EQ(after(kTheta), sample);
  EXPECT_EQ(after(kThetaDot), 0.0);
  EXPECT_EQ(after(kX), x_sample);
  // Carried to the actuation time: finite too.
  EXPECT_TRUE(finite(rig.est.state_at(rig.now + 20 * kMs)));
  // And it converges on the truth again within a few seconds.
  for (int i = 0; i < 80; ++i) {
    rig.cycle();
    ASSERT_TRUE(finite(rig.est.state()));
  }
  EXPECT_NEAR(rig.est.state()(kTheta), rig.sampled(kTheta), 1e-4);
  EXPECT_NEAR(rig.est.state()(kThetaDot), rig.sampled(kThetaDot), 2e-3);
}

TEST(StateEstimator, AGapOf1point1sReinitialisesInsteadOfPredictingAcrossIt) {
  expect_reinitialised_after(1100 * kMs);
}

TEST(StateEstimator, AGapOf5sReinitialisesInsteadOfPredictingAcrossIt) {
  expect_reinitialised_after(5000 * kMs);
}

TEST(StateEstimator, AGapWithinTheBoundIsPredictedThrough) {
  Rig rig;
  for (int i = 0; i < 40; ++i) rig.cycle();
  rig.gap(150 * kMs);  // 3 periods: shorter than 260 ms
  rig.cycle();
  EXPECT_EQ(rig.est.reinitialisations(), 0u);
  EXPECT_NEAR(rig.est.state()(kThetaDot), rig.sampled(kThetaDot), 2e-3)
      << "predicted over the gap, theta_dot was kept";
}

TEST(StateEstimator, GoesInvalidWhenAStreamIsSilentLongerThanItsBound) {
  Rig rig;
  for (int i = 0; i < 10; ++i) rig.cycle();
  ASSERT_TRUE(rig.est.valid());
  // Cycles keep running, but the encoder delivers nothing fresh.
  for (int i = 0; i < 6; ++i) {
    rig.est.update(rig.now, swing_sample(0, 0.0, 0), false,
                   drive_sample(rig.now, rig.truth(kX), rig.truth(kV), ++rig.seq), true);
    rig.advance();
  }
  EXPECT_FALSE(rig.est.valid()) << "the swing estimate is older than 260 ms";
  EXPECT_TRUE(finite(rig.est.state()));
  rig.cycle();
  EXPECT_TRUE(rig.est.valid());
}

TEST(StateEstimator, ANonFiniteSampleNeverEntersIt) {
  Rig rig;
  for (int i = 0; i < 10; ++i) rig.cycle();
  const State before = rig.est.state();
  // Marked fresh by mistake, but NaN / infinite: ignored.
  const std::uint32_t seq = ++rig.seq;
  rig.est.update(rig.now, swing_sample(rig.now, kNaN, seq), true,
                 drive_sample(rig.now, std::numeric_limits<double>::infinity(), kNaN, seq), true);
  EXPECT_TRUE(finite(rig.est.state()));
  EXPECT_NEAR(rig.est.state()(kX), before(kX), 0.05);
  EXPECT_FALSE(rig.est.swing_step_plausible(kNaN, 0.05));
  // A non-finite force is recorded as 0 N and counted.
  rig.est.record_force(rig.now, kNaN);
  EXPECT_EQ(rig.est.non_finite_forces(), 1u);
  EXPECT_TRUE(finite(rig.est.state_at(rig.now + 40 * kMs)));
  rig.advance();
  for (int i = 0; i < 5; ++i) rig.cycle();
  EXPECT_TRUE(finite(rig.est.state()));
  EXPECT_TRUE(rig.est.valid());
}

TEST(SwingObserver, RefusesAStepOutsideZohStepsRange) {
  SwingObserver obs(CraneParams{}, SwingObserverConfig{});
  obs.reset(0.01, 0.02);
  EXPECT_FALSE(obs.predict(1.1, 5.0));
  EXPECT_FALSE(obs.predict(kNaN, 5.0));
  EXPECT_FALSE(obs.predict(-0.1, 5.0));
  EXPECT_EQ(obs.theta_rad(), 0.01);
  EXPECT_EQ(obs.theta_dot_radps(), 0.02);
  EXPECT_TRUE(obs.predict(0.0, 5.0));
  EXPECT_TRUE(obs.predict(1.0, 0.0));
  EXPECT_TRUE(std::isfinite(obs.theta_rad()));
}

}  // namespace
}  // namespace craned::daemon
