// The shipped learned models: the state predictor is never short on random
// held-out states of its envelope nor at the states an adversarial search
// finds from the worst of them, the actual reach measured on the nonlinear
// plant with the braking controller in the loop, for both cranes. The seed
// is chosen at run time and printed (a failure names it; rerun with
// CRANED_TEST_SEED=S to repeat it). The 10 000-state evaluation is
// `crane-learn --evaluate` (docs/safe-distance.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <random>

#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/learning.hpp"
#include "test_models.hpp"

using namespace craned;
using namespace craned::safety;

namespace {

using test::run_time_seed;
using test::Shipped;

class ShippedModel : public ::testing::TestWithParam<Shipped> {};

TEST_P(ShippedModel, IsNeverShortOnHeldOutStatesNorUnderAdversarialSearch) {
  const Shipped p = GetParam();
  const CraneParams crane = load_crane_params(test::source_path(p.crane_file));
  config::MapReader root = config::MapReader::from_file(test::source_path(p.crane_file));
  const auto controllers = read_controllers_config(root, crane);
  const ModelFingerprints expected =
      SafetyCycle::expected_fingerprints(crane, *controllers, p.normal, p.braking);
  const LearnedModel model = load_checked_model(test::source_path(p.model_file), crane, expected);
  ASSERT_TRUE(model.state.has_value());
  const std::uint64_t seed = run_time_seed();
  std::cout << "[ seed     ] " << p.model_file << ": CRANED_TEST_SEED=" << seed << "\n";
  RecordProperty("seed", std::to_string(seed));
  // 1000: the 95th percentile of the target then rests on 50 states (on 300,
  // one seed in a few dozen put the larger crane's p95 just above 2).
  const int n = 1000;
  const PredictorEvaluation e =
      evaluate_predictors(crane, *controllers, p.braking, model, model.state->envelope(), n, seed,
                          BrakingRunSettings{}, 2);
  ASSERT_EQ(e.state_error_m.size(), static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < e.state_error_m.size(); ++i) {
    EXPECT_GE(e.state_error_m[i], 0.0)
        << "seed " << seed << ": state " << e.states[i].transpose() << " actual " << e.actual_m[i];
  }
  // And it is informative: the target on the over-prediction, a
  // property of the whole envelope (median <= 1 and 95th percentile <= 2
  // allowances; crane-learn --evaluate 10000 reports both). On 1000 states
  // the sample p95 is the wrong statistic to assert: the rough cells where
  // the closed loop bifurcates hold a few per cent of the envelope, so the
  // sample p95 jumps between their ratios and the smooth ones' as their
  // count in the sample moves by its binomial spread. Asserted instead: the
  // share of states above 2 allowances is not significantly above 5 %
  // (count <= 5 % of n + 3 binomial standard deviations: a false alarm in
  // about 1 run of 700 if the envelope's share is exactly 5 %; a model
  // with 8 % above 2 fails in about 9 runs of 10 at n = 1000).
  const OverPredictionStats over = over_prediction_stats(e.state_error_m, e.actual_m);
  EXPECT_LE(over.median_ratio, 1.0) << "seed " << seed;
  int above_two = 0;
  for (std::size_t i = 0; i < e.state_error_m.size(); ++i) {
    const double allowance_m = std::max(0.005, 0.03 * e.actual_m[i]);
    if (e.state_error_m[i] > 2.0 * allowance_m) ++above_two;
  }
  const double share = 0.05;
  const double most = share * n + 3.0 * std::sqrt(n * share * (1.0 - share));
  EXPECT_LE(above_two, most) << "seed " << seed << ": " << above_two << " of " << n
                             << " states above 2 allowances (sample p95 " << over.p95_ratio << ")";
  // Every held-out state lies inside the envelope it was drawn from.
  for (const State& s : e.states)
    EXPECT_TRUE(model.state->predict(s[kV], s[kTheta], s[kThetaDot]).in_envelope);

  const AdversarialResult adv =
      adversarial_search(crane, *controllers, p.braking, model, e, 3, 40, BrakingRunSettings{}, 2);
  EXPECT_GT(adv.evaluations, 60);
  EXPECT_EQ(adv.optimistic, 0) << "seed " << seed << ": worst state " << adv.worst.transpose()
                               << " short by " << adv.worst_shortfall_m << " m";
  EXPECT_LT(adv.worst_shortfall_m, 0.0) << "seed " << seed;
}

INSTANTIATE_TEST_SUITE_P(
    Cranes, ShippedModel,
    ::testing::Values(
        Shipped{"config/crane.yaml", "config/safe-distance.yaml", "mpc", "optimal"},
        Shipped{"config/crane.yaml", "config/safe-distance-ua.yaml", "ua", "optimal"},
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

TEST(VelocityModel, MarginCoversEveryLearnedSample) {
  const LearnedModel model =
      load_learned_model(test::source_path("config/safe-distance.yaml"), nullptr);
  ASSERT_GE(model.velocity.samples().size(), 12u);
  EXPECT_DOUBLE_EQ(model.velocity.samples().front().v_mps, 0.0);
  EXPECT_GE(model.velocity.samples().back().v_mps, 0.3 - 0.005);
  for (const VelocitySample& s : model.velocity.samples()) {
    EXPECT_GE(model.velocity.predict(s.v_mps), s.payload_reach_m);
  }
}

// The paper's velocity curve stays what it is: on held-out states of the
// same envelope it is short in a sizeable share (docs/safe-distance.md
// quotes the figure of the 10 000-state evaluation).
TEST(VelocityModel, IsShortOnSwingingHeldOutStates) {
  const auto setup = test::paper_crane();
  const LearnedModel model =
      load_learned_model(test::source_path("config/safe-distance.yaml"), nullptr);
  const std::uint64_t seed = run_time_seed();
  const PredictorEvaluation e =
      evaluate_predictors(setup.crane, *setup.controllers, "optimal", model,
                          model.state->envelope(), 200, seed, BrakingRunSettings{}, 2);
  const ErrorStats st = error_stats(e.velocity_error_m);
  EXPECT_GT(st.optimistic, 0) << "seed " << seed;
}

}  // namespace
