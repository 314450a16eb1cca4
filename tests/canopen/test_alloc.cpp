// The RT calls of the CANopen drivers allocate nothing.
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "bench.hpp"

namespace craned::drivers::canopen {
namespace {

using testing::Bench;
using testing::kMs;

TEST(CanopenRealtime, DriveAndEncoderCyclesDoNotAllocate) {
  Bench bench;
  Cia402Drive drive(bench.env());
  drive.configure(testing::test_drive_config());
  ASSERT_TRUE(drive.activate(bench.now()).ok);
  Cia406Encoder enc(bench.env());
  enc.configure(testing::test_encoder_config());
  ASSERT_TRUE(enc.activate(bench.now()).ok);
  // The test bus records what was sent; give it room so that only the
  // drivers' own allocations would count.
  for (VirtualCanEndpoint* ep : bench.driver_buses) ep->sent.reserve(100'000);
  bench.devices.sent.reserve(100'000);
  for (int i = 0; i < 40; ++i) {
    bench.advance(50 * kMs);  // the simulated devices may allocate; the drivers may not
    craned::testing::AllocationScope scope;
    const TimeNs t = bench.now();
    const DriveFeedback fb = drive.read(t);
    const SwingSample s = enc.read(t);
    drive.command_force(t, 5.0);
    if (i == 20) {
      drive.quick_stop(t);
      drive.enable(t);
      drive.fault_reset(t);
    }
    EXPECT_EQ(scope.count(), 0U) << "cycle " << i;
    EXPECT_TRUE(fb.header.valid && s.header.valid);
  }
}

}  // namespace
}  // namespace craned::drivers::canopen
