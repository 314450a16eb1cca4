// The CiA 406 swing encoder against the simulated encoder on the virtual bus.
#include <gtest/gtest.h>

#include <numbers>

#include "bench.hpp"
#include "craned/drivers/canopen/emcy.hpp"
#include "craned/drivers/canopen/error_frame.hpp"

namespace craned::drivers::canopen {
namespace {

using testing::Bench;
using testing::kMs;
using testing::test_encoder_config;

struct EncoderTest : ::testing::Test {
  Bench bench{false, true};
  Cia406Encoder enc{bench.env()};

  void activate(const Cia406Config& cfg = test_encoder_config()) {
    enc.configure(cfg);
    const Result r = enc.activate(bench.now());
    ASSERT_TRUE(r.ok) << r.message;
  }
  SwingSample cycle(int n = 1) {
    SwingSample s;
    bench.cycles(n, [&](TimeNs t) { s = enc.read(t); });
    return s;
  }
};

TEST_F(EncoderTest, ActivateSetsTheCyclicTimerAndStarts) {
  activate();
  EXPECT_EQ(bench.sim_encoder->od().get(0x6200, 0), 10U);
  EXPECT_EQ(bench.sim_encoder->nmt_state(), NmtState::kOperational);
  const SwingSample s = enc.read(bench.now());
  EXPECT_TRUE(s.header.valid);
  EXPECT_NEAR(s.theta_rad, 0.0, 1e-9);
}

TEST_F(EncoderTest, ReportsTheAngle) {
  activate();
  bench.theta_rad = 0.015;
  const SwingSample s = cycle();
  EXPECT_TRUE(s.header.valid);
  EXPECT_NEAR(s.theta_rad, 0.015, 2 * std::numbers::pi / 4096);
  EXPECT_LE(bench.now() - s.header.stamp_ns, 10 * kMs);
  const std::uint32_t seq = s.header.sequence;
  EXPECT_GE(cycle().header.sequence, seq + 4) << "a new sample every 10 ms";
}

TEST_F(EncoderTest, DirectionAndZeroOffsetFromConfig) {
  auto cfg = test_encoder_config();
  cfg.scaling.direction = -1;  // the encoder counts the other way than the sim was set up
  activate(cfg);
  bench.theta_rad = 0.1;
  EXPECT_NEAR(cycle().theta_rad, -0.1, 2e-3);
  auto cfg2 = test_encoder_config();
  cfg2.scaling.zero_offset_counts = 1100;  // 100 counts off the sim's zero
  enc.deactivate(bench.now());
  activate(cfg2);
  bench.theta_rad = 0.0;
  EXPECT_NEAR(cycle().theta_rad, -100 * 2 * std::numbers::pi / 4096, 1e-9);
}

TEST_F(EncoderTest, ImplausibleJumpInvalidatesTheSample) {
  activate();
  bench.theta_rad = 0.01;
  ASSERT_TRUE(cycle().header.valid);
  bench.sim_encoder->set_jump(0.5);
  bench.advance(10 * kMs);
  SwingSample s = enc.read(bench.now());
  EXPECT_FALSE(s.header.valid) << "0.5 rad in 10 ms";
  EXPECT_GE(enc.counters().implausible, 1U);
  bench.advance(10 * kMs);
  s = enc.read(bench.now());
  EXPECT_TRUE(s.header.valid) << "steady again after the step";
  EXPECT_NEAR(s.theta_rad, 0.51, 2e-3);
}

TEST_F(EncoderTest, StaleWhenTheEncoderFallsSilent) {
  activate();
  bench.sim_encoder->silent = true;
  SwingSample s = cycle();
  EXPECT_TRUE(s.header.valid) << "50 ms old is still fresh (stale_ms = 100)";
  s = cycle(2);
  EXPECT_FALSE(s.header.valid);
  const std::uint32_t seq = s.header.sequence;
  EXPECT_EQ(cycle().header.sequence, seq) << "no new samples";
}

TEST_F(EncoderTest, EmcyInvalidatesUntilReset) {
  activate();
  Emcy e;
  e.code = 0x5000;
  bench.devices.send(make_emcy(2, e));
  EXPECT_FALSE(cycle().header.valid);
  EXPECT_EQ(enc.active_emcy(), 0x5000);
  bench.devices.send(make_emcy(2, Emcy{}));
  EXPECT_TRUE(cycle().header.valid);
}

TEST_F(EncoderTest, BusOffInvalidates) {
  activate();
  bench.devices.send(make_error_frame(kErrBusOff));
  EXPECT_FALSE(cycle().header.valid);
  EXPECT_TRUE(enc.bus_health().bus_off());
}

TEST_F(EncoderTest, MalformedFramesCounted) {
  activate();
  bench.driver_bus->inject(make_frame(0x182, {1, 2}));
  CanFrame rtr = make_frame(0x182, {});
  rtr.can_id |= kCanRtrFlag;
  bench.driver_bus->inject(rtr);
  bench.driver_bus->inject(make_frame(0x082, {1}));
  bench.driver_bus->inject(make_frame(0x555, {1}));
  const SwingSample s = enc.read(bench.now());
  EXPECT_TRUE(s.header.valid);
  EXPECT_EQ(enc.counters().malformed_frames, 3U);
  EXPECT_EQ(enc.counters().unexpected_frames, 1U);
}

TEST_F(EncoderTest, StepsPerRevolutionMismatchFailsActivation) {
  auto cfg = test_encoder_config();
  cfg.scaling.steps_per_rev = 8192;
  cfg.scaling.total_range = 8192;
  enc.configure(cfg);
  const Result r = enc.activate(bench.now());
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.message.find("0x6001"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("8192"), std::string::npos) << r.message;
}

TEST(EncoderActivation, NoPositionValueFails) {
  Bench bench{false, true};
  bench.sim_encoder->od().set(0x1800, 1, 0x80000182);  // TPDO1 switched off in the device
  Cia406Encoder enc(bench.env());
  enc.configure(test_encoder_config());
  const Result r = enc.activate(bench.now());
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.message.find("TPDO1"), std::string::npos) << r.message;
  EXPECT_FALSE(enc.read(bench.now()).header.valid);
}

}  // namespace
}  // namespace craned::drivers::canopen
