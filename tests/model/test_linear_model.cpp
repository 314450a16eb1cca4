// Linearisation, ZOH discretisation and the condensed prediction matrices.
#include <gtest/gtest.h>

#include <cmath>

#include "craned/model/linear_model.hpp"
#include "craned/model/plant.hpp"

using namespace craned;

namespace {

TEST(LinearModel, ContinuousMatricesMatchTheCorrectedEquations) {
  const CraneParams p;
  const LinearModel c = linearise(p);
  EXPECT_DOUBLE_EQ(c.A(kX, kV), 1.0);
  EXPECT_DOUBLE_EQ(c.A(kV, kTheta), 5.0 * 9.8 / 20.0);
  EXPECT_DOUBLE_EQ(c.A(kThetaDot, kTheta),
                   -25.0 * 9.8 / (1.6 * 20.0));  // with l (erratum of eq. 7)
  EXPECT_DOUBLE_EQ(c.B[kV], 1.0 / 20.0);
  EXPECT_DOUBLE_EQ(c.B[kThetaDot], -1.0 / (1.6 * 20.0));
}

TEST(LinearModel, ZohOfADoubleIntegratorIsExact) {
  LinearModel c;
  c.A.setZero();
  c.A(0, 1) = 1.0;
  c.B.setZero();
  c.B[1] = 1.0;
  const LinearModel d = discretise_zoh(c, 0.1);
  EXPECT_NEAR(d.A(0, 1), 0.1, 1e-15);
  EXPECT_NEAR(d.B[0], 0.005, 1e-15);
  EXPECT_NEAR(d.B[1], 0.1, 1e-15);
}

TEST(LinearModel, DiscreteModelTracksTheNonlinearPlantAtSmallSwing) {
  const CraneParams p;
  const NonlinearPlant plant(p);
  const LinearModel d = discrete_model(p);
  State nl = make_state(0.0, 0.1, 0.002, -0.001);
  State lin = nl;
  double worst = 0.0;
  for (int k = 0; k < 20; ++k) {  // 1 s
    const double force = 2.0 * std::sin(0.7 * k);
    nl = plant.step(nl, force, p.period_s);
    lin = d.A * lin + d.B * force;
    worst = std::max(worst, (nl - lin).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(std::abs(nl[kTheta]), 1e-3);  // the input did excite a swing
}

void expect_prediction_matches_simulation(const LinearModel& d, const Prediction& pr,
                                          const std::vector<int>& move_of_period) {
  const State s0 = make_state(0.3, -0.1, 0.01, 0.02);
  Eigen::VectorXd U(pr.moves());
  for (int j = 0; j < pr.moves(); ++j) U[j] = 1.0 + 0.5 * j * (j % 2 ? -1 : 1);
  const Eigen::VectorXd Y = pr.P * s0 + pr.Psi * U;
  State s = s0;
  for (int k = 1; k <= pr.horizon(); ++k) {
    s = d.A * s + d.B * U[move_of_period[static_cast<std::size_t>(k - 1)]];
    for (int c = 0; c < kStateSize; ++c) {
      EXPECT_NEAR(Y[Prediction::row(k, c)], s[c], 1e-12) << "k=" << k << " c=" << c;
    }
  }
}

TEST(LinearModel, PredictionHoldsTheLastMoveAfterNc) {
  const LinearModel d = discrete_model(CraneParams{});
  const Prediction pr = predict(d, 12, 4);
  ASSERT_EQ(pr.P.rows(), 48);
  ASSERT_EQ(pr.Psi.cols(), 4);
  expect_prediction_matches_simulation(d, pr, {0, 1, 2, 3, 3, 3, 3, 3, 3, 3, 3, 3});
}

TEST(LinearModel, PredictionWithInputBlocking) {
  const LinearModel d = discrete_model(CraneParams{});
  const Prediction pr = predict_blocked(d, {1, 2, 3});
  ASSERT_EQ(pr.horizon(), 6);
  expect_prediction_matches_simulation(d, pr, {0, 1, 1, 2, 2, 2});
}

TEST(LinearModel, PredictionRejectsBadHorizons) {
  const LinearModel d = discrete_model(CraneParams{});
  EXPECT_THROW(predict(d, 5, 6), std::invalid_argument);
  EXPECT_THROW(predict(d, 5, 0), std::invalid_argument);
  EXPECT_THROW(predict_blocked(d, {}), std::invalid_argument);
  EXPECT_THROW(predict_blocked(d, {2, 0}), std::invalid_argument);
}

}  // namespace

namespace {

TEST(ZohStep, AgreesWithTheMatrixExponentialOverAnyStep) {
  const CraneParams p;
  const LinearModel c = linearise(p);
  for (double dt : {0.0, 1e-4, 0.001, 0.0037, 0.02, 0.05, 0.2, 1.0}) {
    const LinearModel reference = discretise_zoh(c, dt);
    const LinearModel rt = zoh_step(c, dt);
    EXPECT_LT((rt.A - reference.A).cwiseAbs().maxCoeff(), 1e-12) << "dt = " << dt;
    EXPECT_LT((rt.B - reference.B).cwiseAbs().maxCoeff(), 1e-13) << "dt = " << dt;
  }
  const LinearModel zero = zoh_step(c, 0.0);
  EXPECT_TRUE(zero.A.isIdentity(0.0));
  EXPECT_TRUE(zero.B.isZero(0.0));
}

TEST(ZohStep, TwoHalfStepsMakeOneStep) {
  const CraneParams p;
  const LinearModel c = linearise(p);
  const State s0 = make_state(0.3, 0.25, 0.015, -0.02);
  const double f = 6.5;
  const LinearModel half = zoh_step(c, 0.013);
  const LinearModel full = zoh_step(c, 0.026);
  const State twice = half.A * (half.A * s0 + half.B * f) + half.B * f;
  const State once = full.A * s0 + full.B * f;
  EXPECT_LT((twice - once).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(ZohStep, AStepOutsideZeroToOneSecondIsNaNNotClamped) {
  const LinearModel c = linearise(CraneParams{});
  EXPECT_TRUE(std::isnan(zoh_step(c, -1e-3).A(0, 0)));
  EXPECT_TRUE(std::isnan(zoh_step(c, 1.5).B[1]));
  EXPECT_TRUE(std::isnan(zoh_step(c, std::nan("")).A(1, 1)));
}

}  // namespace
