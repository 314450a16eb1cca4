// DelayCompensator: carrying a sampled state over the time to the force's
// acting instant, with the forces that really act in between.
#include "craned/daemon/delay_compensator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "craned/model/plant.hpp"

namespace craned::daemon {
namespace {

constexpr TimeNs kMs = 1'000'000;

DelayCompensationConfig with_delay(double delay_s) {
  DelayCompensationConfig c;
  c.actuation_delay_s = delay_s;
  return c;
}

TEST(DelayCompensator, NoTimeToCarryOverLeavesTheStateAsItIs) {
  DelayCompensator dc(CraneParams{}, with_delay(0.0));
  const State s = make_state(0.4, 0.2, 0.01, -0.03);
  EXPECT_EQ(dc.carry(s, 5 * kMs, 5 * kMs), s);
  EXPECT_EQ(dc.carry(s, 6 * kMs, 5 * kMs), s) << "backwards: nothing";
  EXPECT_EQ(dc.align(s, 5 * kMs, 5 * kMs, 5 * kMs), s);
}

TEST(DelayCompensator, ForcesActOneDelayAfterTheirCommand) {
  DelayCompensator dc(CraneParams{}, with_delay(0.004));
  EXPECT_EQ(dc.acting_time(100 * kMs), 104 * kMs);
  EXPECT_EQ(dc.force_at(0), 0.0) << "nothing commanded yet";
  dc.record(100 * kMs, 3.0);
  dc.record(150 * kMs, -2.0);
  EXPECT_EQ(dc.force_at(103 * kMs), 0.0);
  EXPECT_EQ(dc.force_at(104 * kMs), 3.0);
  EXPECT_EQ(dc.force_at(153 * kMs), 3.0);
  EXPECT_EQ(dc.force_at(154 * kMs), -2.0);
  EXPECT_EQ(dc.force_at(10'000 * kMs), -2.0);

  std::vector<std::pair<double, double>> pieces;
  dc.for_each_piece(90 * kMs, 160 * kMs, [&](double dt, double f) { pieces.emplace_back(dt, f); });
  ASSERT_EQ(pieces.size(), 3u);
  EXPECT_NEAR(pieces[0].first, 0.014, 1e-12);
  EXPECT_EQ(pieces[0].second, 0.0);
  EXPECT_NEAR(pieces[1].first, 0.050, 1e-12);
  EXPECT_EQ(pieces[1].second, 3.0);
  EXPECT_NEAR(pieces[2].first, 0.006, 1e-12);
  EXPECT_EQ(pieces[2].second, -2.0);
}

TEST(DelayCompensator, ACoastingTrolleyMovesOnAtItsSpeed) {
  DelayCompensator dc(CraneParams{}, with_delay(0.0));
  const State s = make_state(1.0, 0.3, 0.0, 0.0);
  const State later = dc.carry(s, 0, 20 * kMs);
  EXPECT_NEAR(later(kX), 1.0 + 0.3 * 0.020, 1e-12);
  EXPECT_NEAR(later(kV), 0.3, 1e-12);
  EXPECT_NEAR(later(kTheta), 0.0, 1e-15);
}

TEST(DelayCompensator, TheCarryFollowsTheNonlinearPlantThroughAForceChange) {
  const CraneParams p;
  const NonlinearPlant plant(p);
  DelayCompensator dc(p, with_delay(0.003));
  dc.record(0, 8.0);          // acts from 3 ms
  dc.record(10 * kMs, -9.0);  // acts from 13 ms
  const State s0 = make_state(0.2, 0.28, 0.018, -0.02);
  State truth = s0;
  for (int ms = 0; ms < 30; ++ms)
    truth = plant.step(truth, ms < 3 ? 0.0 : ms < 13 ? 8.0 : -9.0, 1e-3);
  const State carried = dc.carry(s0, 0, 30 * kMs);
  EXPECT_NEAR(carried(kX), truth(kX), 2e-6);
  EXPECT_NEAR(carried(kV), truth(kV), 2e-5);
  EXPECT_NEAR(carried(kTheta), truth(kTheta), 2e-6);
  EXPECT_NEAR(carried(kThetaDot), truth(kThetaDot), 2e-5);
  // And it is not the state it started from: the carry matters at this size.
  EXPECT_GT(std::abs(carried(kThetaDot) - s0(kThetaDot)), 50 * 2e-5);
  EXPECT_GT(std::abs(carried(kX) - s0(kX)), 1000 * 2e-6);
}

TEST(DelayCompensator, EachBlockIsCarriedFromItsOwnStamp) {
  const CraneParams p;
  DelayCompensator dc(p, with_delay(0.0));
  const State s = make_state(0.5, 0.25, 0.01, 0.02);
  const State aligned = dc.align(s, 2 * kMs, 9 * kMs, 12 * kMs);
  const State from_drive = dc.carry(s, 2 * kMs, 12 * kMs);
  const State from_swing = dc.carry(s, 9 * kMs, 12 * kMs);
  EXPECT_EQ(aligned(kX), from_drive(kX));
  EXPECT_EQ(aligned(kV), from_drive(kV));
  EXPECT_EQ(aligned(kTheta), from_swing(kTheta));
  EXPECT_EQ(aligned(kThetaDot), from_swing(kThetaDot));
  EXPECT_NEAR(aligned(kX), 0.5 + 0.25 * 0.010, 1e-5);
}

TEST(DelayCompensator, ACarryLongerThanTheHorizonIsCutAndCounted) {
  DelayCompensationConfig c = with_delay(0.0);
  c.max_horizon_s = 0.1;
  DelayCompensator dc(CraneParams{}, c);
  const State s = make_state(0.0, 0.2, 0.0, 0.0);
  EXPECT_NEAR(dc.carry(s, 0, 100 * kMs)(kX), 0.020, 1e-12);
  EXPECT_EQ(dc.horizon_limited(), 0u);
  EXPECT_NEAR(dc.carry(s, 0, 300 * kMs)(kX), 0.020, 1e-12);
  EXPECT_EQ(dc.horizon_limited(), 1u);
}

TEST(DelayCompensator, DisabledItChangesNothing) {
  DelayCompensationConfig c = with_delay(0.02);
  c.enabled = false;
  DelayCompensator dc(CraneParams{}, c);
  dc.record(0, 10.0);
  const State s = make_state(0.4, 0.2, 0.01, -0.03);
  EXPECT_EQ(dc.carry(s, 0, 40 * kMs), s);
  EXPECT_EQ(dc.align(s, 0, 10 * kMs, 40 * kMs), s);
}

TEST(DelayCompensator, TheHistoryWrapsAndKeepsTheNewestForces) {
  DelayCompensator dc(CraneParams{}, with_delay(0.0));
  for (int k = 0; k < 3 * DelayCompensator::kHistory; ++k) dc.record(k * 50 * kMs, k);
  const int last = 3 * DelayCompensator::kHistory - 1;
  EXPECT_EQ(dc.force_at(last * 50 * kMs), last);
  EXPECT_EQ(dc.force_at((last - 3) * 50 * kMs + 1), last - 3);
  // Older than everything kept: the oldest force kept, not 0.
  EXPECT_EQ(dc.force_at(0), last - DelayCompensator::kHistory + 1);
}

TEST(DelayCompensator, OutOfRangeSettingsAreRefused) {
  EXPECT_THROW(DelayCompensator(CraneParams{}, with_delay(-0.001)), std::invalid_argument);
  EXPECT_THROW(DelayCompensator(CraneParams{}, with_delay(0.2)), std::invalid_argument);
  DelayCompensationConfig c;
  c.max_horizon_s = 0.0;
  EXPECT_THROW(DelayCompensator(CraneParams{}, c), std::invalid_argument);
}

}  // namespace
}  // namespace craned::daemon

namespace craned::daemon {
namespace {

TEST(DelayCompensator, TheTrolleysPastPositionIsExactAtConstantDeceleration) {
  DelayCompensator dc(CraneParams{}, with_delay(0.0));
  EXPECT_TRUE(std::isnan(dc.trolley_x_at(0, 0, 0.0, 0.0))) << "no sample yet";
  auto x_at = [](double t) { return 0.3 * t - 0.5 * t * t; };  // braking at 1 m/s^2
  auto v_at = [](double t) { return 0.3 - t; };
  for (int k = 0; k <= 5; ++k) {
    const double t = 0.05 * k;
    dc.record_drive_sample(k * 50 * kMs, x_at(t), v_at(t));
  }
  dc.record_drive_sample(250 * kMs, 99.0, 99.0);  // a repeated stamp is ignored
  // The present (carried) state at 280 ms, beyond the newest sample.
  const TimeNs now = 280 * kMs;
  const double x_now = x_at(0.28), v_now = v_at(0.28);
  for (int ms : {3, 50, 77, 120, 249, 250, 263, 280}) {
    EXPECT_NEAR(dc.trolley_x_at(ms * kMs, now, x_now, v_now), x_at(ms * 1e-3), 1e-12)
        << ms << " ms";
  }
  // After the present: on at its speed; before the oldest: back at its speed.
  EXPECT_NEAR(dc.trolley_x_at(290 * kMs, now, x_now, v_now), x_now + v_now * 0.01, 1e-12);
  EXPECT_NEAR(dc.trolley_x_at(-10 * kMs, now, x_now, v_now), -0.3 * 0.01, 1e-12);
}

}  // namespace
}  // namespace craned::daemon
