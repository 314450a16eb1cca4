#include "craned/daemon/rt_setup.hpp"

#include <gtest/gtest.h>
#include <sched.h>

#include <atomic>
#include <fstream>
#include <string>

namespace craned::daemon {
namespace {

int first_allowed_cpu() {
  cpu_set_t set;
  CPU_ZERO(&set);
  sched_getaffinity(0, sizeof set, &set);
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) return c;
  }
  return 0;
}

long locked_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmLck:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// Whether SCHED_FIFO is permitted depends on the machine (capabilities,
// RLIMIT_RTPRIO): both outcomes are valid, but the report must match what
// the thread really got, and a refusal must say so.
TEST(RtThread, ReportMatchesTheSchedulingTheThreadRunsWith) {
  RtThread t;
  SchedulingInfo seen;
  std::atomic<bool> ran{false};
  RtThreadOptions options;
  options.priority = 10;
  options.cpu = first_allowed_cpu();
  const RtThreadResult r = t.start(options, [&] {
    prefault_stack(64 * 1024);
    seen = current_scheduling();
    ran = true;
  });
  ASSERT_TRUE(r.started) << r.warning;
  t.join();
  EXPECT_TRUE(ran);
  if (r.fifo) {
    EXPECT_EQ(seen.policy, SCHED_FIFO);
    EXPECT_EQ(seen.priority, 10);
  } else {
    EXPECT_EQ(seen.policy, SCHED_OTHER);
    EXPECT_NE(r.warning.find("SCHED_FIFO"), std::string::npos) << r.warning;
  }
  EXPECT_TRUE(r.pinned) << r.warning;  // a CPU this process may use
}

TEST(RtThread, NormalPriorityRequestedGivesNormalSchedulingAndNoWarning) {
  RtThread t;
  SchedulingInfo seen;
  RtThreadOptions options;
  options.priority = 0;
  options.cpu = -1;
  const RtThreadResult r = t.start(options, [&] { seen = current_scheduling(); });
  ASSERT_TRUE(r.started);
  t.join();
  EXPECT_FALSE(r.fifo);
  EXPECT_FALSE(r.pinned);
  EXPECT_TRUE(r.warning.empty()) << r.warning;
  EXPECT_EQ(seen.policy, SCHED_OTHER);
}

TEST(RtThread, ANonexistentCpuIsDroppedWithAWarningAndTheThreadStillRuns) {
  RtThread t;
  std::atomic<bool> ran{false};
  RtThreadOptions options;
  options.priority = 0;
  options.cpu = CPU_SETSIZE - 1;
  const RtThreadResult r = t.start(options, [&] { ran = true; });
  ASSERT_TRUE(r.started);
  t.join();
  EXPECT_TRUE(ran);
  EXPECT_FALSE(r.pinned);
  EXPECT_NE(r.warning.find("CPU"), std::string::npos) << r.warning;
}

TEST(LockMemory, ReportsFailureWithAReasonOrSucceeds) {
#if defined(__SANITIZE_ADDRESS__)
  // Only the sanitizer build (build-asan/) skips: the Release build of
  // tools/test runs this test.
  GTEST_SKIP() << "mlockall would try to lock AddressSanitizer's shadow memory";
#endif
  const MemoryLockResult r = lock_memory(1 << 20);
  if (r.locked) {
    EXPECT_GT(locked_kib(), 1024);  // at least the prefaulted heap is resident and locked
  } else {
    EXPECT_NE(r.warning.find("mlockall"), std::string::npos) << r.warning;
  }
}

}  // namespace
}  // namespace craned::daemon
