// SimEncoder: latency, sampling, noise statistics, quantisation, faults.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "craned/drivers/sim/encoder.hpp"
#include "sim_helpers.hpp"

namespace craned::drivers::sim {
namespace {

using test::configure;
using test::kMs;
using test::make_world;

TEST(SimEncoder, ASampleShowsTheSwingAsItWasLatencyAgo) {
  auto world = make_world("initial_state: {theta_rad: 0.02}");
  world->start(0);
  SimEncoder enc(world);
  configure(enc, "latency_s: 0.05\nsample_period_s: 0.01");
  ASSERT_TRUE(enc.activate(0).ok);

  const TimeNs now = 604 * kMs;  // a quarter swing period in: theta changes fastest
  const SwingSample s = enc.read(now);
  ASSERT_TRUE(s.header.valid);
  EXPECT_EQ(s.header.stamp_ns, 550 * kMs);  // newest sample measured <= now - 50 ms
  EXPECT_EQ(s.header.sequence, 56u);        // sample k = 55
  EXPECT_EQ(s.theta_rad, world->state_at(550 * kMs)[kTheta]);
  // The swing moves fast enough that the delay shows.
  EXPECT_GT(std::abs(s.theta_rad - world->state()[kTheta]), 1e-3);
}

TEST(SimEncoder, SequenceCountsSamplesOfTheSource) {
  auto world = make_world("{}");
  world->start(0);
  SimEncoder enc(world);
  configure(enc, "sample_period_s: 0.01");
  ASSERT_TRUE(enc.activate(0).ok);
  EXPECT_EQ(enc.read(0).header.sequence, 1u);
  EXPECT_EQ(enc.read(5 * kMs).header.sequence, 1u);  // nothing new: the same sample again
  EXPECT_EQ(enc.read(10 * kMs).header.sequence, 2u);
  EXPECT_EQ(enc.read(60 * kMs).header.sequence, 7u);  // read late: five samples skipped
}

TEST(SimEncoder, NoiseHasTheConfiguredSpreadAndRepeatsWithTheSeed) {
  auto world = make_world("history_s: 0.05");  // at rest: theta = 0
  world->start(0);
  SimEncoder a(world), b(world), c(world);
  configure(a, "noise_std_rad: 0.001\nseed: 7\nsample_period_s: 0.001");
  configure(b, "noise_std_rad: 0.001\nseed: 7\nsample_period_s: 0.001");
  configure(c, "noise_std_rad: 0.001\nseed: 8\nsample_period_s: 0.001");
  for (auto* e : {&a, &b, &c}) ASSERT_TRUE(e->activate(0).ok);

  const int n = 20000;
  double sum = 0.0, sum2 = 0.0;
  int same_ab = 0, same_ac = 0;
  for (int i = 0; i < n; ++i) {
    const TimeNs t = i * kMs;
    const double va = a.read(t).theta_rad, vb = b.read(t).theta_rad, vc = c.read(t).theta_rad;
    sum += va;
    sum2 += va * va;
    same_ab += va == vb;
    same_ac += va == vc;
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 4.0 * 0.001 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.001, 0.03 * 0.001);
  EXPECT_EQ(same_ab, n);  // same seed, same noise
  EXPECT_LT(same_ac, 5);  // another seed, other noise
}

TEST(SimEncoder, QuantisesToItsCounts) {
  auto world = make_world("initial_state: {theta_rad: 0.0123}");
  world->start(0);
  SimEncoder enc(world);
  configure(enc, "counts_per_rev: 4096");
  ASSERT_TRUE(enc.activate(0).ok);
  const double q = 2.0 * std::numbers::pi / 4096;
  const double v = enc.read(0).theta_rad;
  EXPECT_NEAR(v / q, std::round(v / q), 1e-9);
  EXPECT_NEAR(v, 0.0123, q / 2);
}

TEST(SimEncoder, InvalidWhenNotActiveAndOnInjectedFaults) {
  auto world = make_world("{}");
  world->start(0);
  SimEncoder enc(world);
  configure(enc, "{}");
  EXPECT_FALSE(enc.read(0).header.valid);  // not active yet
  ASSERT_TRUE(enc.activate(0).ok);
  EXPECT_TRUE(enc.read(10 * kMs).header.valid);

  enc.inject_fault(SensorFault::kStale);
  const auto stale = enc.read(500 * kMs);
  EXPECT_EQ(stale.header.sequence, 2u);  // frozen: the loop must see it age
  enc.inject_fault(SensorFault::kInvalid);
  const auto bad = enc.read(600 * kMs);
  EXPECT_GT(bad.header.sequence, 2u);
  EXPECT_FALSE(bad.header.valid);
  enc.inject_fault(SensorFault::kNone);
  EXPECT_TRUE(enc.read(700 * kMs).header.valid);
  enc.deactivate(800 * kMs);
  EXPECT_FALSE(enc.read(900 * kMs).header.valid);
}

TEST(SimEncoder, RejectsBadParametersNamingTheKey) {
  auto world = make_world("history_s: 0.1");
  SimEncoder enc(world);
  auto key_of = [&](const std::string& text) -> std::string {
    try {
      configure(enc, text);
    } catch (const config::ConfigError& e) {
      return e.key_path();
    }
    return "(no error)";
  };
  EXPECT_EQ(key_of("latency_s: 0.2"), "latency_s");  // longer than the world keeps
  EXPECT_EQ(key_of("sample_period_s: 0"), "sample_period_s");
  EXPECT_EQ(key_of("noise_std: 0.1"), "noise_std");
  EXPECT_EQ(key_of("counts_per_rev: -1"), "counts_per_rev");
  EXPECT_EQ(key_of("latency_s: 0.05"), "(no error)");
  EXPECT_FALSE(SimEncoder(world).activate(0).ok);  // never configured
}

}  // namespace
}  // namespace craned::drivers::sim
