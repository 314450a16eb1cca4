// StatePredictor on small grids: the envelope flag and its causes, the
// region margins of the stop-performance monitor, interpolation at nodes,
// a learned grid covering its own check lattice, and learning that does not
// depend on the number of threads.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "craned/controllers/factory.hpp"
#include "craned/model/plant.hpp"
#include "craned/safety/offline/braking_run.hpp"
#include "craned/safety/offline/model_fitting.hpp"
#include "test_models.hpp"

using namespace craned;
using namespace craned::safety;

namespace {

double omega_to_rate(const StatePredictor& p, double omega_rad) {
  return omega_rad / std::sqrt(p.rope_length_m() / p.gravity_mps2());
}

}  // namespace

TEST(StatePredictor, InsideTheEnvelopeNoFlag) {
  const auto setup = test::paper_crane();
  const StatePredictor p = test::synthetic_state(setup.crane);
  const StateEnvelope& e = p.envelope();
  for (double v : {-e.v_mps, 0.0, 0.1, e.v_mps}) {
    for (double th : {-e.theta_rad, 0.0, e.theta_rad}) {
      for (double om : {-e.omega_rad, 0.0, e.omega_rad}) {
        const StatePrediction r = p.predict(v, th, omega_to_rate(p, om) * (1.0 - 1e-12));
        EXPECT_TRUE(r.in_envelope) << v << " " << th << " " << om;
        EXPECT_EQ(r.outside, kInsideEnvelope);
        EXPECT_GE(r.cell, 0);
        EXPECT_GE(r.region, 0);
      }
    }
  }
}

TEST(StatePredictor, OutsideTheEnvelopeSaysWhy) {
  const auto setup = test::paper_crane();
  const StatePredictor p = test::synthetic_state(setup.crane);
  const StateEnvelope& e = p.envelope();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    double v, theta, omega;
    std::uint8_t expected;
  };
  const Case cases[] = {
      {1.01 * e.v_mps, 0.0, 0.0, kSpeedOutside},
      {-1.01 * e.v_mps, 0.0, 0.0, kSpeedOutside},
      {0.1, 1.01 * e.theta_rad, 0.0, kSwingAngleOutside},
      {0.1, 0.0, -1.01 * e.omega_rad, kSwingRateOutside},
      {2.0, -0.1, 0.1, kSpeedOutside | kSwingAngleOutside | kSwingRateOutside},
      {nan, 0.0, 0.0, kNotFinite},
      {0.1, inf, 0.0, kNotFinite},
      {0.1, 0.0, nan, kNotFinite},
  };
  for (const Case& c : cases) {
    const StatePrediction r = p.predict(c.v, c.theta, omega_to_rate(p, c.omega));
    EXPECT_FALSE(r.in_envelope) << c.v << " " << c.theta << " " << c.omega;
    EXPECT_EQ(r.outside, c.expected) << c.v << " " << c.theta << " " << c.omega;
    EXPECT_TRUE(std::isfinite(r.reach_m));
    EXPECT_EQ(p.envelope_exit(c.v, c.theta, omega_to_rate(p, c.omega)), c.expected);
  }
  // A non-finite state gets the largest prediction of the envelope, never a NaN.
  const StatePrediction r = p.predict(nan, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(r.reach_m, p.envelope_max_reach_m());
  EXPECT_EQ(r.cell, -1);
  EXPECT_EQ(r.region, -1);
}

TEST(StatePredictor, InterpolatesExactlyAtNodesAndAddsTheCellMargin) {
  const auto setup = test::paper_crane();
  const StatePredictor p = test::synthetic_state(setup.crane);
  for (int iv = 0; iv < p.v_node_count(); ++iv) {
    // (the two nodes at v = 0 are looked up inside the zero band, where both
    // directions apply: LearnedGridCoversItsCheckLattice checks them)
    if (iv == p.spec().v_nodes - 1 || iv == p.spec().v_nodes) continue;
    const State s = p.node_state(iv, 1, 1);
    const std::size_t n = p.node_index(iv, 1, 1);
    EXPECT_NEAR(p.interpolate(s[kV], s[kTheta], s[kThetaDot]).reach_m, p.data().reach_m[n], 1e-12);
    const StatePrediction r = p.predict(s[kV], s[kTheta], s[kThetaDot]);
    EXPECT_NEAR(r.reach_m,
                p.data().reach_m[n] + p.data().reach_margin_m[static_cast<std::size_t>(r.cell)],
                1e-12);
  }
}

TEST(StatePredictor, RegionMarginsWidenNeverNarrowAndReset) {
  const auto setup = test::paper_crane();
  StatePredictor p = test::synthetic_state(setup.crane);
  const double v = 0.2, th = 0.005, thd = 0.01;
  const StatePrediction before = p.predict(v, th, thd);
  ASSERT_GE(before.region, 0);
  EXPECT_DOUBLE_EQ(before.region_margin_m, 0.0);
  EXPECT_TRUE(p.widen_region(before.region, 0.05));
  StatePrediction after = p.predict(v, th, thd);
  EXPECT_NEAR(after.reach_m, before.reach_m + 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(after.region_margin_m, 0.05);
  // Never narrowed by a smaller value.
  EXPECT_TRUE(p.widen_region(before.region, 0.01));
  EXPECT_DOUBLE_EQ(p.region_margin_m(before.region), 0.05);
  // Other regions are untouched.
  const StatePrediction other = p.predict(-0.2, th, thd);
  ASSERT_NE(other.region, before.region);
  EXPECT_DOUBLE_EQ(other.region_margin_m, 0.0);
  // Bad input is refused and changes nothing.
  EXPECT_FALSE(p.widen_region(-1, 0.1));
  EXPECT_FALSE(p.widen_region(p.region_count(), 0.1));
  EXPECT_FALSE(p.widen_region(before.region, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(p.widen_region(before.region, -0.1));
  EXPECT_DOUBLE_EQ(p.region_margin_m(before.region), 0.05);
  // A non-finite state includes the largest widened margin.
  EXPECT_NEAR(p.predict(std::nan(""), 0, 0).reach_m, p.envelope_max_reach_m() + 0.05, 1e-12);
  p.reset_region_margins();
  EXPECT_DOUBLE_EQ(p.predict(v, th, thd).reach_m, before.reach_m);
}

TEST(StatePredictor, RegionsTileTheEnvelope) {
  const auto setup = test::paper_crane();
  const StatePredictor p = test::synthetic_state(setup.crane);
  std::mt19937_64 rng(5);
  std::vector<int> seen(static_cast<std::size_t>(p.region_count()), 0);
  for (int i = 0; i < 2000; ++i) {
    const State s = random_state_in(rng, p.envelope(), p.rope_length_m(), p.gravity_mps2());
    const int r = p.region_of(s[kV], s[kTheta], s[kThetaDot]);
    ASSERT_GE(r, 0);
    ASSERT_LT(r, p.region_count());
    ++seen[static_cast<std::size_t>(r)];
    const RegionBounds b = p.region_bounds(r);
    const double omega = std::sqrt(p.rope_length_m() / p.gravity_mps2()) * s[kThetaDot];
    EXPECT_LE(b.v_lo_mps, s[kV]);
    EXPECT_GE(b.v_hi_mps, s[kV]);
    EXPECT_LE(b.theta_lo_rad, s[kTheta]);
    EXPECT_GE(b.theta_hi_rad, s[kTheta]);
    EXPECT_LE(b.omega_lo_rad, omega);
    EXPECT_GE(b.omega_hi_rad, omega);
  }
  for (int n : seen) EXPECT_GT(n, 0);
}

TEST(StatePredictor, FromPartsRefusesBadData) {
  const auto setup = test::paper_crane();
  const StatePredictor good = test::synthetic_state(setup.crane);
  auto rebuild = [&](StateGridData d) {
    return StatePredictor::from_parts(good.rope_length_m(), good.gravity_mps2(), good.envelope(),
                                      good.spec(), std::move(d));
  };
  StateGridData d = good.data();
  d.reach_m.pop_back();
  EXPECT_THROW(rebuild(d), std::invalid_argument);
  d = good.data();
  d.reach_m[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(rebuild(d), std::invalid_argument);
  d = good.data();
  d.reach_margin_m[2] = 0.0;  // below the spec's extra
  EXPECT_THROW(rebuild(d), std::invalid_argument);
  d = good.data();
  d.stop_time_s[0] = -1.0;
  EXPECT_THROW(rebuild(d), std::invalid_argument);
  EXPECT_NO_THROW(rebuild(good.data()));
}

// A tiny learned grid: its prediction covers every point of its own check
// lattice (the construction), and the result is the same in 1 and 2 threads.
TEST(StatePredictor, LearnedGridCoversItsCheckLatticeAndIgnoresTheThreadCount) {
  const auto setup = test::paper_crane();
  const StateEnvelope env{0.2, 0.01, 0.01};
  StateGridSpec g;
  g.v_nodes = 2;  // per direction: -0.2, -0, +0, +0.2
  g.theta_nodes = 2;
  g.omega_nodes = 2;
  g.region_v = 2;
  g.region_theta = 1;
  g.region_omega = 1;
  const auto make = [&]() {
    return make_braking_controller("optimal", setup.crane, *setup.controllers);
  };
  StateLearnReport report;
  const StatePredictor one =
      learn_state_predictor(make, setup.crane, env, g, BrakingRunSettings{}, 1, &report);
  const StatePredictor two =
      learn_state_predictor(make, setup.crane, env, g, BrakingRunSettings{}, 2);
  EXPECT_EQ(report.lattice_runs, 6 * 3 * 3);
  EXPECT_EQ(one.data().reach_m, two.data().reach_m);
  EXPECT_EQ(one.data().reach_margin_m, two.data().reach_margin_m);
  // Every lattice point (k = 2): the prediction is at least the actual reach
  // plus the extra; the two speeds at 0 are -/+kZeroSpeedBandMps.
  const NonlinearPlant plant(setup.crane);
  auto braking = make();
  const double s = std::sqrt(setup.crane.rope_length_m / setup.crane.gravity_mps2);
  for (double v : {-0.2, -0.1, -kZeroSpeedBandMps, kZeroSpeedBandMps, 0.1, 0.2}) {
    for (int b = 0; b < 3; ++b) {
      for (int c = 0; c < 3; ++c) {
        const State x = make_state(0.0, v, -0.01 + 0.01 * b, (-0.01 + 0.01 * c) / s);
        const double actual =
            run_braking(*braking, plant, x, 0.0, BrakingRunSettings{}).sample.payload_reach_m;
        EXPECT_GE(one.predict(x[kV], x[kTheta], x[kThetaDot]).reach_m,
                  actual + g.reach_extra_m - 1e-8)
            << x.transpose();
      }
    }
  }
  // Inside the zero band: the larger of both directions.
  for (double th : {-0.01, 0.0, 0.01}) {
    const double at_zero = one.predict(0.0, th, 0.0).reach_m;
    EXPECT_GE(at_zero, one.predict(-kZeroSpeedBandMps, th, 0.0).reach_m - 1e-7);
    EXPECT_GE(at_zero, one.predict(kZeroSpeedBandMps, th, 0.0).reach_m - 1e-7);
    EXPECT_GE(
        at_zero + 1e-7,
        std::max(one.predict(-1e-4, th, 0.0).reach_m, one.predict(1e-4, th, 0.0).reach_m) - 0.001);
  }
}
