// Braking controllers judged on the nonlinear plant (simulate_braking): the
// shortest-stop BrakingMpc against the computed physical limit, from rest and
// from swinging states of the envelope; the paper's MPC and UA braking within
// the swing bound; symmetry of braking from negative velocities.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <ostream>
#include <string>

#include "craned/controllers/braking_limit.hpp"
#include "craned/controllers/braking_mpc.hpp"
#include "craned/controllers/braking_sim.hpp"
#include "craned/controllers/uniform_acceleration.hpp"
#include "test_support.hpp"

namespace craned {
namespace {

constexpr double kSwingBound_rad = 0.0205;
constexpr double kResidualBound_rad = 0.002;
constexpr double kForceBound_n = 10.0 + 1e-9;
/// Speed tolerance over v_max on the nonlinear plant (between samples too).
constexpr double kSpeedTolerance_mps = 1e-3;

BrakingResult brake(const std::string& kind, const State& initial, double duration_s) {
  const auto& s = test::setup();
  auto controller = make_braking_controller(kind, s.crane, *s.controllers);
  BrakingSimOptions options;
  options.duration_s = duration_s;
  return simulate_braking(s.crane, *controller, initial, options);
}

/// A braking never speeds the trolley up past max(v_max, |v0|).
double speed_bound(double v0) {
  return std::max(test::setup().crane.v_max_mps, std::abs(v0)) + kSpeedTolerance_mps;
}

void expect_safe_stop(const BrakingResult& r, const std::string& what, double v0) {
  EXPECT_TRUE(r.stopped) << what;
  EXPECT_LE(r.max_speed_mps, speed_bound(v0)) << what;
  EXPECT_LE(r.max_swing_rad, kSwingBound_rad) << what;
  EXPECT_LE(r.residual_swing_rad, kResidualBound_rad) << what;
  EXPECT_LE(r.max_force_n, kForceBound_n) << what;
  EXPECT_EQ(r.failed_steps, 0) << what;
}

// --- the physical limit -----------------------------------------------------

BrakingLimitOptions quick_limit() {
  BrakingLimitOptions o;
  o.horizon_steps = 90;  // 4.5 s: enough to stop from v_max at rest swing
  o.tolerance_m = 1e-4;
  return o;
}

/// The limit from a state, computed once per state and process (it is the
/// slowest computation of these tests).
double limit_of(const State& initial) {
  static std::map<std::array<double, 4>, double> cache;
  const std::array<double, 4> key{initial[0], initial[1], initial[2], initial[3]};
  const auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  const BrakingLimit limit = compute_braking_limit(test::setup().crane, initial, quick_limit());
  EXPECT_TRUE(limit.ok);
  return cache[key] = limit.payload_reach_m;
}

TEST(BrakingLimit, ReproducesThePaperNotesFigures) {
  const auto& s = test::setup();
  const double v0[] = {0.1, 0.2, 0.3};
  const double expected[] = {0.051, 0.152, 0.305};  // paper-notes.md
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(limit_of(make_state(0, v0[i], 0, 0)), expected[i], 0.02 * expected[i]) << v0[i];
  }
  const BrakingLimit direct =
      compute_braking_limit(s.crane, make_state(0, -0.2, 0, 0), quick_limit());
  ASSERT_TRUE(direct.ok);
  EXPECT_NEAR(direct.payload_reach_m, limit_of(make_state(0, 0.2, 0, 0)), 1e-5);  // mirror
}

// --- BrakingMpc ("optimal") -------------------------------------------------

class OptimalFromRestSwing : public ::testing::TestWithParam<double> {};

TEST_P(OptimalFromRestSwing, ReachesWithinFivePercentOfTheLimit) {
  const double v0 = GetParam();
  const State initial = make_state(0.0, v0, 0.0, 0.0);
  const double limit = limit_of(initial);
  const BrakingResult r = brake("optimal", initial, 8.0);
  expect_safe_stop(r, "v0 = " + std::to_string(v0), v0);
  EXPECT_LE(r.payload_reach_m, 1.05 * limit) << "v0 = " << v0;
  // The trolley stops under the payload: it never ends beyond the reach.
  EXPECT_LE(r.trolley_distance_m, r.payload_reach_m + 1e-6);
  EXPECT_LT(r.stop_time_s, 3.0);
}

INSTANTIATE_TEST_SUITE_P(Speeds, OptimalFromRestSwing, ::testing::Values(0.1, 0.2, 0.3));

struct EnvelopeCase {
  double v0, theta0, thetadot0;
};

// Readable test names in ctest (instead of the raw bytes).
void PrintTo(const EnvelopeCase& c, std::ostream* os) {
  *os << "v0=" << c.v0 << " theta0=" << c.theta0 << " thetadot0=" << c.thetadot0;
}

class OptimalFromEnvelope : public ::testing::TestWithParam<EnvelopeCase> {};

TEST_P(OptimalFromEnvelope, KeepsTheBoundsAndComesToRest) {
  const EnvelopeCase c = GetParam();
  const BrakingResult r = brake("optimal", make_state(0.0, c.v0, c.theta0, c.thetadot0), 8.0);
  expect_safe_stop(r,
                   "v0 " + std::to_string(c.v0) + " theta0 " + std::to_string(c.theta0) +
                       " thetadot0 " + std::to_string(c.thetadot0),
                   c.v0);
}

// Swing amplitude sqrt(theta^2 + l/g theta_dot^2) = 0.015 rad = 0.75 theta_max
// (the envelope edge): theta_dot = 0.015 sqrt(g/l) = 0.0371 rad/s, and the
// diagonal states 0.0106 / 0.02625.
std::vector<EnvelopeCase> envelope_cases() {
  std::vector<EnvelopeCase> out;
  const double edge[][2] = {{0.015, 0.0},       {-0.015, 0.0},     {0.0, 0.03712},
                            {0.0, -0.03712},    {0.0106, 0.02625}, {-0.0106, -0.02625},
                            {0.0106, -0.02625}, {-0.0106, 0.02625}};
  for (double v0 : {0.3, -0.2}) {
    for (const auto& e : edge) out.push_back({v0, e[0], e[1]});
  }
  out.push_back({0.0, 0.015, 0.0});
  out.push_back({0.1, 0.0, 0.03712});
  return out;
}

INSTANTIATE_TEST_SUITE_P(Edge, OptimalFromEnvelope, ::testing::ValuesIn(envelope_cases()));

TEST(BrakingMpc, SwingingStateStopsCloseToItsOwnLimit) {
  // The limit moves with the swing state; the controller follows it.
  const State initial = make_state(0.0, 0.2, 0.0, 0.03712);
  const double limit = limit_of(initial);
  const BrakingResult r = brake("optimal", initial, 8.0);
  EXPECT_LE(r.payload_reach_m, 1.05 * limit);
  EXPECT_GT(limit, 1.2 * limit_of(make_state(0, 0.2, 0, 0)));
}

TEST(BrakingMpc, NeverSpeedsUpPastVmaxFromSwingingStates) {
  // From v_max with the payload swinging (amplitude 0.015 rad, 16 phases) the
  // shortest-reach plan without a speed row brakes, then accelerates the
  // trolley under the payload that swung ahead: up to 0.325 m/s in this set
  // (phases 5..7 of 16, e.g. theta = 0, theta_dot = 0.0371 rad/s: 0.322 m/s).
  const auto& s = test::setup();
  const double amplitude = 0.015;
  const double lg = std::sqrt(s.crane.rope_length_m / s.crane.gravity_mps2);
  for (const double v0 : {0.3, -0.3}) {
    for (int p = 0; p < 16; ++p) {
      const double phase = 2.0 * std::numbers::pi * p / 16.0;
      const double sign = v0 > 0.0 ? 1.0 : -1.0;  // mirrored swing for v0 < 0
      const State initial = make_state(0.0, v0, sign * amplitude * std::cos(phase),
                                       sign * amplitude * std::sin(phase) / lg);
      const BrakingResult r = brake("optimal", initial, 8.0);
      const std::string what = "v0 " + std::to_string(v0) + " phase " + std::to_string(p) + "/16";
      expect_safe_stop(r, what, v0);  // includes max |v| <= v_max + 1e-3
    }
  }
}

TEST(BrakingMpc, BrakingFromAboveVmaxStaysFeasibleAndNeverSpeedsUp) {
  // Outside the envelope (|v0| > v_max): the speed row caps at |v0|, so the
  // QP stays feasible and the swing bound holds; the speed never rises.
  for (const State& initial :
       {make_state(0.0, 0.35, 0.0, 0.0), make_state(0.0, 0.35, 0.0, 0.03712),
        make_state(0.0, 0.35, -0.0106, 0.02625), make_state(0.0, -0.35, 0.0106, -0.02625)}) {
    const BrakingResult r = brake("optimal", initial, 8.0);
    expect_safe_stop(r,
                     "v0 " + std::to_string(initial[kV]) + " theta0 " +
                         std::to_string(initial[kTheta]) + " thetadot0 " +
                         std::to_string(initial[kThetaDot]),
                     initial[kV]);
  }
}

TEST(BrakingMpc, NegativeVelocityIsTheMirrorImage) {
  const BrakingResult fwd = brake("optimal", make_state(0.0, 0.2, 0.01, -0.02), 6.0);
  const BrakingResult back = brake("optimal", make_state(0.0, -0.2, -0.01, 0.02), 6.0);
  EXPECT_NEAR(fwd.payload_reach_m, back.payload_reach_m, 1e-6);
  EXPECT_NEAR(fwd.trolley_distance_m, back.trolley_distance_m, 1e-6);
  EXPECT_NEAR(fwd.max_swing_rad, back.max_swing_rad, 1e-9);
}

TEST(BrakingMpc, ReportsAtRestAndHoldsThere) {
  const auto& s = test::setup();
  BrakingMpc mpc(s.crane, s.controllers->braking_mpc);
  BrakingSimOptions options;
  options.duration_s = 6.0;
  options.record_trajectory = true;
  const BrakingResult r = simulate_braking(s.crane, mpc, make_state(0, 0.15, 0, 0), options);
  EXPECT_TRUE(mpc.last_step().at_rest);
  EXPECT_DOUBLE_EQ(mpc.last_swing_slack_rad(), 0.0);
  // After the stop the trolley stays where it stopped.
  const State& end = r.trajectory.back().state;
  EXPECT_NEAR(end[kX], r.trolley_distance_m, 1e-9);
  for (const BrakingSample& sample : r.trajectory) {
    if (sample.t_s > r.stop_time_s + 0.1) {
      EXPECT_NEAR(sample.state[kX], end[kX], 1e-3);
    }
  }
}

TEST(BrakingMpc, BrakesAgainAfterComingToRest) {
  // The same instance, reused for a second braking, brakes like a new one.
  const auto& s = test::setup();
  BrakingMpc reused(s.crane, s.controllers->braking_mpc);
  BrakingSimOptions options;
  options.duration_s = 5.0;
  simulate_braking(s.crane, reused, make_state(0, -0.25, 0.005, 0.0), options);
  ASSERT_TRUE(reused.last_step().at_rest);
  BrakingMpc fresh(s.crane, s.controllers->braking_mpc);
  const State initial = make_state(0, 0.2, -0.01, 0.02);
  const BrakingResult again = simulate_braking(s.crane, reused, initial, options);
  const BrakingResult first = simulate_braking(s.crane, fresh, initial, options);
  expect_safe_stop(again, "second braking", initial[kV]);
  EXPECT_NEAR(again.payload_reach_m, first.payload_reach_m, 1e-3);
}

TEST(BrakingMpc, QpSizeIsSmall) {
  const auto& s = test::setup();
  BrakingMpc mpc(s.crane, s.controllers->braking_mpc);
  EXPECT_EQ(mpc.qp_variables(),
            static_cast<int>(s.controllers->braking_mpc.block_lengths.size()) + 2);
  EXPECT_EQ(mpc.qp_constraints(), 4 * mpc.horizon_steps());
  EXPECT_LE(mpc.qp_variables(), 40);
}

// --- PaperBrakingMpc and UA -------------------------------------------------

class OtherBrakingControllers : public ::testing::TestWithParam<std::tuple<const char*, double>> {};

TEST_P(OtherBrakingControllers, StopWithinTheSwingBound) {
  const auto [kind, v0] = GetParam();
  const BrakingResult r = brake(kind, make_state(0.0, v0, 0.0, 0.0), 14.0);
  expect_safe_stop(r, std::string(kind) + " v0 = " + std::to_string(v0), v0);
  EXPECT_GT(r.trolley_distance_m, 0.0);
}

INSTANTIATE_TEST_SUITE_P(RestSwing, OtherBrakingControllers,
                         ::testing::Combine(::testing::Values("paper", "ua"),
                                            ::testing::Values(0.1, 0.2, 0.3)));

TEST(BrakingComparison, OptimalStopsShorterThanThePaperAndUa) {
  const State initial = make_state(0.0, 0.2, 0.0, 0.0);
  const double optimal = brake("optimal", initial, 6.0).payload_reach_m;
  EXPECT_LT(optimal, brake("paper", initial, 14.0).payload_reach_m);
  EXPECT_LT(optimal, brake("ua", initial, 14.0).payload_reach_m);
}

TEST(UniformAcceleration, BrakingProfileIsShapedOverOneSwingPeriod) {
  const auto& s = test::setup();
  UniformAcceleration ua(s.crane, s.controllers->uniform_acceleration,
                         UniformAcceleration::Mode::kBraking);
  const double period = 2.0 * std::numbers::pi / s.crane.swing_frequency_radps();
  EXPECT_NEAR(ua.ramp_time_s(), period, 1e-12);
  ua.start(make_state(0, 0.3, 0, 0), 2.0);
  // Speed 0.3 m/s cannot reach 0.2 m/s^2 within two ramps: a triangle.
  EXPECT_NEAR(ua.profile_duration_s(), 2.0 * period, 1e-9);
  EXPECT_NEAR(ua.reference(0.0).v_mps, 0.3, 1e-12);
  EXPECT_NEAR(ua.reference(ua.profile_duration_s()).v_mps, 0.0, 1e-9);
  double previous = 0.3;
  for (double t = 0.0; t <= ua.profile_duration_s(); t += 0.01) {
    const UniformAcceleration::Reference r = ua.reference(t);
    EXPECT_LE(r.v_mps, previous + 1e-12);  // never speeds up
    EXPECT_LE(std::abs(r.a_mps2), s.controllers->uniform_acceleration.accel_mps2 + 1e-12);
    previous = r.v_mps;
  }
}

TEST(UniformAcceleration, BrakingFromHighSpeedHoldsTheConfiguredDeceleration) {
  const auto& s = test::setup();
  UniformAcceleration ua(s.crane, s.controllers->uniform_acceleration,
                         UniformAcceleration::Mode::kBraking);
  ua.start(make_state(0, 1.0, 0, 0), 0.0);  // a long decel: the plateau at a is reached
  const double a = s.controllers->uniform_acceleration.accel_mps2;
  const double mid = 0.5 * ua.profile_duration_s();
  EXPECT_NEAR(ua.reference(mid).a_mps2, -a, 1e-12);
  EXPECT_NEAR(ua.profile_duration_s(), 1.0 / a + ua.ramp_time_s(), 1e-9);
}

}  // namespace
}  // namespace craned
