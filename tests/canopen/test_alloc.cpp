// The RT calls of the CANopen drivers allocate nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "alloc_counter.hpp"
#include "bench.hpp"

namespace craned::drivers::canopen {
namespace {

using testing::Bench;
using testing::kMs;

void run_cycles_without_allocation(bool can_log) {
  Bench bench;
  const std::string log_base = ::testing::TempDir() + "craned-alloc-" + std::to_string(::getpid());
  Cia402Drive drive(bench.env());
  Cia402Config dc = testing::test_drive_config();
  if (can_log) dc.can_log = log_base + "-drive.log";
  drive.configure(dc);
  ASSERT_TRUE(drive.activate(bench.now()).ok);
  Cia406Encoder enc(bench.env());
  Cia406Config ec = testing::test_encoder_config();
  if (can_log) ec.can_log = log_base + "-encoder.log";
  enc.configure(ec);
  ASSERT_TRUE(enc.activate(bench.now()).ok);
  ASSERT_EQ(drive.can_log_counters().has_value(), can_log);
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
  if (can_log) {
    EXPECT_GT(enc.can_log_counters()->queued, 100U) << "the frames went to the log";
    EXPECT_EQ(enc.can_log_counters()->dropped, 0U);
    drive.deactivate(bench.now());
    enc.deactivate(bench.now());
    std::remove(dc.can_log.c_str());
    std::remove(ec.can_log.c_str());
  }
}

TEST(CanopenRealtime, DriveAndEncoderCyclesDoNotAllocate) {
  run_cycles_without_allocation(false);
}

// With can_log: the RT side only copies a record into the SpscQueue (the
// writer thread's formatting allocates on its own thread).
TEST(CanopenRealtime, CyclesWithTheCanLogDoNotAllocate) {
  run_cycles_without_allocation(true);
}

}  // namespace
}  // namespace craned::drivers::canopen
