// read() in the RT cycle allocates nothing, also while new scans stream in
// from sick-sim (the I/O thread's allocations are not counted: the counter
// is per thread).
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "alloc_counter.hpp"
#include "craned/config/config_reader.hpp"
#include "craned/drivers/sick/cola_scanner.hpp"
#include "sim_process.hpp"

namespace craned::drivers::sick {
namespace {

TEST(SickRtAlloc, ReadWhileScansStreamAllocatesNothing) {
  test::Simulator sim({"--person", "3,0", "--frequency-hz", "50"});
  ASSERT_GT(sim.port(), 0);
  ColaScanner scanner;
  const auto params = DriverParameters::from_text(
      "host: 127.0.0.1\nport: " + std::to_string(sim.port()) + "\n", "scanner.yaml");
  scanner.configure(params);
  const Result r = scanner.activate(test::mono_now());
  ASSERT_TRUE(r.ok) << r.message;

  static RangeScan scan;
  std::uint32_t first = 0, last = 0;
  std::size_t allocations = 0;
  for (int i = 0; i < 1000 && last < first + 10; ++i) {
    {
      craned::testing::AllocationScope scope;
      scanner.read(test::mono_now(), scan);
      allocations += scope.count();
    }
    if (first == 0) first = scan.header.sequence;
    last = scan.header.sequence;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GE(last, first + 10);  // new scans were taken over while counting
  EXPECT_EQ(allocations, 0u);
  scanner.deactivate(test::mono_now());
}

}  // namespace
}  // namespace craned::drivers::sick
