// The danger zone's one-period look-ahead (lookahead.hpp) with the shipped
// learned models, on the nonlinear plant: not braking now and braking at the
// next cycle instead, after any force of this period, ends with the payload
// no further than the reach the zone counted; and without the look-ahead the
// reach of braking now is short of that in a sizeable share of states (on
// the plant by up to about 70 mm for the shipped cranes). The seed is chosen
// at run time and printed (CRANED_TEST_SEED=S repeats it).
#include "craned/safety/lookahead.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <random>

#include "craned/controllers/factory.hpp"
#include "craned/model/plant.hpp"
#include "craned/safety/offline/braking_run.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "test_models.hpp"

using namespace craned;
using namespace craned::safety;

namespace {

using test::run_time_seed;
using test::Shipped;

class LookaheadWithModel : public ::testing::TestWithParam<Shipped> {};

// The learned reach of a side-frame state (the envelope's edge when it is
// outside: the crane that leaves the box faults at the next cycle).
double reach_m(const StatePredictor& p, const State& s) {
  return p.predict(s[kV], s[kTheta], s[kThetaDot]).reach_m;
}

}  // namespace

TEST_P(LookaheadWithModel, BrakingOnePeriodLaterEndsInsideTheZoneOfThisPeriod) {
  const Shipped sh = GetParam();
  const std::string crane_file = test::source_path(sh.crane_file);
  const CraneParams crane = load_crane_params(crane_file);
  config::MapReader root = config::MapReader::from_file(crane_file);
  const auto controllers = read_controllers_config(root, crane);
  const LearnedModel model = load_checked_model(
      test::source_path(sh.model_file), crane,
      SafetyCycle::expected_fingerprints(crane, *controllers, sh.normal, sh.braking));
  ASSERT_TRUE(model.state.has_value());
  const StatePredictor& pred = *model.state;
  const StateEnvelope env = pred.envelope();
  const NonlinearPlant plant(crane);
  const OnePeriodLookahead look(crane);
  SafetyCycle cycle(crane, controllers, sh.normal, sh.braking,
                    test::default_settings(PredictorKind::kState), model);

  const std::uint64_t seed = run_time_seed();
  std::cout << "[ seed     ] " << sh.model_file << ": CRANED_TEST_SEED=" << seed << "\n";
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double theta_dot_scale = std::sqrt(crane.gravity_mps2 / crane.rope_length_m);
  const double T = crane.period_s, l = crane.rope_length_m;

  double worst_excess_m = -1.0;  // with the look-ahead: must stay <= tolerance
  int short_without = 0;         // braking-now reach alone short of braking next cycle
  double most_short_without_m = 0.0;
  const int n = 3000;
  const int kPhysicalRuns = 300;
  int physically_short_without = 0;  // braking one period later beyond x_d(s_k) by > 1 mm
  int left_envelope = 0;             // the force took the next state out of the envelope
  for (int i = 0; i < n; ++i) {
    // A state inside the box, and the force this period holds: the extremes
    // and anything between.
    const double v = env.v_mps * unit(rng);
    const double theta = env.theta_rad * unit(rng);
    const double theta_dot = theta_dot_scale * env.omega_rad * unit(rng);
    const double f = i % 4 == 0   ? crane.force_max_n
                     : i % 4 == 1 ? -crane.force_max_n
                                  : crane.force_max_n * unit(rng);
    State s0;
    s0 << 0.0, v, theta, theta_dot;
    if (!pred.predict(v, theta, theta_dot).in_envelope) continue;
    // What the cycle counts (the same rule as SafetyCycle::side_zone).
    const ReachableBox box = look.reachable(v, theta, theta_dot);
    const double counted_m =
        std::max(reach_m(pred, s0), box.shift_max_m + pred.bound_over_box(box.lo, box.hi).reach_m);
    // What braking at the next cycle needs, from the nonlinear plant's state.
    const State s1 = plant.step(s0, f, T);
    const double needed_m =
        s1[kX] - v * T + l * (std::sin(s1[kTheta]) - std::sin(theta)) + reach_m(pred, s1);
    worst_excess_m = std::max(worst_excess_m, needed_m - counted_m);
    // On the plant: brake one period later with the braking controller, for
    // the first states (each run simulates the whole stop).
    // Only where the next state is inside the envelope: a force that takes
    // the crane out of it makes the next cycle fault (outside_envelope) and
    // brake, and the zone claims no bound for the part of the box beyond it
    // (docs/safe-distance.md, "The one-period look-ahead").
    const bool next_inside = pred.predict(s1[kV], s1[kTheta], s1[kThetaDot]).in_envelope;
    if (!next_inside) ++left_envelope;
    if (i < kPhysicalRuns && next_inside) {
      const auto braking = make_braking_controller(sh.braking, crane, *controllers);
      const BrakingRun run = run_braking(*braking, plant, s1, 0.0, BrakingRunSettings{});
      const double actual_m = s1[kX] - v * T + l * (std::sin(s1[kTheta]) - std::sin(theta)) +
                              run.sample.payload_reach_m;
      EXPECT_LE(actual_m, counted_m)
          << "seed " << seed << ": state " << s0.transpose() << ", force " << f << " N";
      if (actual_m > reach_m(pred, s0) + 1e-3) ++physically_short_without;
    }
    const double short_m = needed_m - reach_m(pred, s0);
    if (short_m > 1e-4) ++short_without;
    most_short_without_m = std::max(most_short_without_m, short_m);

    // The cycle's zone uses that reach: for a state moving towards +x (the
    // side the cycle shows when nothing is in sight), its x_d is counted_m.
    if (v > 2.0 * kMovingOnMps) {
      CycleInput in;
      in.t_s = i * T;
      in.state = s0;
      in.covered = {true, true};
      const CycleOutput out = cycle.step(in);
      ASSERT_EQ(out.travel_side, 0);
      EXPECT_NEAR(out.x_d_m, counted_m, 1e-12) << "state " << s0.transpose();
    }
  }
  std::cout << "[ measured ] worst (needed - counted) " << worst_excess_m * 1e3
            << " mm; the learned reach of braking now is short of braking one period later in "
            << short_without << " of " << n << " states, by up to " << most_short_without_m * 1e3
            << " mm; on the plant in " << physically_short_without << " of " << kPhysicalRuns
            << "; the next state left the envelope in " << left_envelope << " of " << n << "\n";
  // The box bound holds up to the linear model's one-period error on the
  // nonlinear plant (micrometres).
  EXPECT_LE(worst_excess_m, 1e-5) << "seed " << seed;
  // And the look-ahead is needed: without it the zone would count less than
  // braking one period later needs, in the learned reach and on the plant.
  EXPECT_GT(short_without, n / 20) << "seed " << seed;
  EXPECT_GT(most_short_without_m, 1e-2) << "seed " << seed;
  EXPECT_GT(physically_short_without, kPhysicalRuns / 20) << "seed " << seed;
}

// StatePredictor::set_speed_tolerance on the nonlinear plant: a state
// whose speed is up to the tolerance beyond the learned box (the speed
// noise at cruise) is inside, and its extrapolated reach is never short of
// what the braking controller needs from it.
TEST_P(LookaheadWithModel, SpeedsWithinTheToleranceBeyondTheBoxArePredictedNeverShort) {
  const Shipped sh = GetParam();
  const std::string crane_file = test::source_path(sh.crane_file);
  const CraneParams crane = load_crane_params(crane_file);
  config::MapReader root = config::MapReader::from_file(crane_file);
  const auto controllers = read_controllers_config(root, crane);
  LearnedModel model = load_checked_model(
      test::source_path(sh.model_file), crane,
      SafetyCycle::expected_fingerprints(crane, *controllers, sh.normal, sh.braking));
  ASSERT_TRUE(model.state.has_value());
  StatePredictor& pred = *model.state;
  const StateEnvelope env = pred.envelope();
  const double tolerance_mps = 0.002;
  // Without the tolerance (as learned) such a state is outside.
  EXPECT_EQ(pred.envelope_exit(env.v_mps + 0.5 * tolerance_mps, 0.0, 0.0), kSpeedOutside);
  pred.set_speed_tolerance(tolerance_mps);
  EXPECT_EQ(pred.envelope_exit(env.v_mps + 0.5 * tolerance_mps, 0.0, 0.0), kInsideEnvelope);
  EXPECT_EQ(pred.envelope_exit(-env.v_mps - tolerance_mps, 0.0, 0.0), kInsideEnvelope);
  EXPECT_EQ(pred.envelope_exit(env.v_mps + 1.01 * tolerance_mps, 0.0, 0.0), kSpeedOutside);

  const NonlinearPlant plant(crane);
  const std::uint64_t seed = run_time_seed();
  std::cout << "[ seed     ] " << sh.model_file << ": CRANED_TEST_SEED=" << seed << "\n";
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), fraction(0.0, 1.0);
  const double theta_dot_scale = std::sqrt(crane.gravity_mps2 / crane.rope_length_m);
  double least_spare_m = 1e9;
  for (int i = 0; i < 120; ++i) {
    const double sign = i % 2 == 0 ? 1.0 : -1.0;
    const double v = sign * (env.v_mps + tolerance_mps * fraction(rng));
    const double theta = env.theta_rad * unit(rng);
    const double theta_dot = theta_dot_scale * env.omega_rad * unit(rng);
    const StatePrediction p = pred.predict(v, theta, theta_dot);
    ASSERT_TRUE(p.in_envelope) << "v " << v;
    // Never below the prediction at the box's face.
    EXPECT_GE(p.reach_m, pred.predict(sign * env.v_mps, theta, theta_dot).reach_m);
    // As learned: the state itself (run_braking measures the reach in the
    // braking direction, the sign of v).
    State s0;
    s0 << 0.0, v, theta, theta_dot;
    const auto braking = make_braking_controller(sh.braking, crane, *controllers);
    const BrakingRun run = run_braking(*braking, plant, s0, 0.0, BrakingRunSettings{});
    EXPECT_LE(run.sample.payload_reach_m, p.reach_m)
        << "seed " << seed << ": state " << s0.transpose();
    EXPECT_LE(run.sample.stop_time_s, p.stop_time_s)
        << "seed " << seed << ": state " << s0.transpose();
    least_spare_m = std::min(least_spare_m, p.reach_m - run.sample.payload_reach_m);
  }
  std::cout << "[ measured ] least spare reach beyond the box: " << least_spare_m * 1e3 << " mm\n";

  // A tolerance beyond a quarter of the speed node spacing is refused.
  const double dv_mps = env.v_mps / (pred.spec().v_nodes - 1);
  EXPECT_THROW(pred.set_speed_tolerance(0.3 * dv_mps), std::invalid_argument);
  EXPECT_THROW(pred.set_speed_tolerance(-1e-4), std::invalid_argument);
  EXPECT_THROW(pred.set_speed_tolerance(std::nan("")), std::invalid_argument);
  // Unset, the cycle takes 2 mm/s or a quarter of the spacing, the smaller.
  {
    SafetySettings unset = test::default_settings(PredictorKind::kState);
    ASSERT_FALSE(unset.safe_distance.envelope_speed_tolerance_mps.has_value());
    const SafetyCycle cycle(crane, controllers, sh.normal, sh.braking, unset, model);
    EXPECT_EQ(cycle.model().state->speed_tolerance_mps(),
              std::min(kDefaultEnvelopeSpeedToleranceMps, 0.25 * dv_mps));
  }
  // Through the configuration: the error names the key.
  SafetySettings settings = test::default_settings(PredictorKind::kState);
  settings.safe_distance.envelope_speed_tolerance_mps = 0.3 * dv_mps;
  try {
    SafetyCycle cycle(crane, controllers, sh.normal, sh.braking, settings, model);
    ADD_FAILURE() << "a tolerance of 0.3 dv was accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("envelope_speed_tolerance_mps"), std::string::npos)
        << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cranes, LookaheadWithModel,
    ::testing::Values(
        Shipped{"config/crane.yaml", "config/safe-distance.yaml", "mpc", "optimal"},
        Shipped{"config/crane.yaml", "config/safe-distance-fast.yaml", "fast", "optimal"},
        Shipped{"config/crane-large.yaml", "config/safe-distance-large.yaml", "mpc", "optimal"}),
    [](const ::testing::TestParamInfo<Shipped>& shipped) {
      std::string name = shipped.param.model_file;
      name = name.substr(name.rfind('/') + 1);
      name = name.substr(0, name.find('.'));
      for (char& c : name) {
        if (c == '-') c = '_';
      }
      return name;
    });
