// The committed learned model (config/safe-distance.yaml): the state-aware
// predictor is never optimistic on held-out states of the envelope, the
// actual reach measured on the nonlinear plant with the braking controller.
#include <gtest/gtest.h>

#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/offline/learning.hpp"
#include "test_models.hpp"

using namespace craned;
using namespace craned::safety;

TEST(StatePredictor, NeverOptimisticOnHeldOutStates) {
  const auto setup = test::paper_crane();
  const ModelFingerprints expected =
      SafetyCycle::expected_fingerprints(setup.crane, *setup.controllers, "mpc", "optimal");
  const LearnedModel model =
      load_learned_model(test::source_path("config/safe-distance.yaml"), &expected);
  ASSERT_TRUE(model.state.has_value());
  // A seed used neither for the calibration (7) nor for the documented evaluation (2026).
  const PredictorEvaluation e =
      evaluate_predictors(setup.crane, *setup.controllers, "optimal", model, 60, 11,
                          0.75 * setup.crane.theta_max_rad, BrakingRunSettings{});
  ASSERT_EQ(e.state_error_m.size(), 60u);
  for (std::size_t i = 0; i < e.state_error_m.size(); ++i) {
    EXPECT_GE(e.state_error_m[i], 0.0)
        << "state " << e.states[i].transpose() << " actual " << e.actual_m[i];
  }
  // And it is informative: on average well below the worst case over the envelope.
  const ErrorStats st = error_stats(e.state_error_m);
  EXPECT_LT(st.median_m, 0.05);
}

TEST(VelocityModel, MarginCoversEveryLearnedSample) {
  const auto setup = test::paper_crane();
  const LearnedModel model =
      load_learned_model(test::source_path("config/safe-distance.yaml"), nullptr);
  ASSERT_GE(model.velocity.samples().size(), 12u);
  EXPECT_DOUBLE_EQ(model.velocity.samples().front().v_mps, 0.0);
  EXPECT_GE(model.velocity.samples().back().v_mps, 0.3 - 0.005);
  for (const VelocitySample& s : model.velocity.samples()) {
    EXPECT_GE(model.velocity.predict(s.v_mps), s.payload_reach_m);
  }
}
