// The real-time cycle allocates nothing: the full cycle (sim drivers,
// perception, the real SafetyCycle with the MPCs, queues) over 1000 cycles
// that include the paper scenario's braking decision, the braking itself and
// the hold in front of the person, counted by the allocation counter
// (tests/support, replaces malloc/new in this executable).
#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "craned/daemon/control_loop.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

/// Consumes what the other threads would (popping never allocates).
template <typename OnRecord>
void consume(testing::LoopRig& rig, OnRecord&& on_record) {
  CycleRecord r;
  while (rig.telemetry().try_pop(r)) on_record(r);
  dds::EventRecord e;
  while (rig.channels().events.try_pop(e)) {
  }
  dds::StateRecord s;
  while (rig.channels().state.try_pop(s)) {
  }
}

TEST(ControlLoopAllocations, ThousandCyclesWithABrakingAllocateNothing) {
  testing::LoopRig rig;
  int braking_decisions = 0, braking_cycles = 0, holding_cycles = 0;
  TimeNs now = 0;
  std::size_t allocations = 0;
  {
    craned::testing::AllocationScope scope;
    for (int i = 0; i < 1000; ++i) {
      rig.loop().step(now);
      now += rig.period_ns();
      consume(rig, [&](const CycleRecord& r) {
        braking_decisions += r.braking_started ? 1 : 0;
        braking_cycles += r.mode == safety::Mode::kBraking ? 1 : 0;
        holding_cycles += r.mode == safety::Mode::kHolding ? 1 : 0;
      });
    }
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(braking_decisions, 1);
  EXPECT_GT(braking_cycles, 10);
  EXPECT_GT(holding_cycles, 100);
}

TEST(ControlLoopAllocations, TheTimedLoopWithFullQueuesAndShutdownAllocatesNothing) {
  testing::LoopRig rig;
  SimulatedClock clock(0);
  auto metrics = std::make_unique<MetricsQueue>();  // the metrics thread's queue, too
  rig.loop().set_metrics_queue(metrics.get());
  std::size_t allocations = 0;
  {
    craned::testing::AllocationScope scope;
    // Nobody drains: the queues fill up and the loop drops (and counts).
    rig.loop().run(clock, 0, 1000);
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_GE(rig.loop().counters().cycles, 1000u);
  EXPECT_GT(rig.loop().counters().telemetry_dropped, 0u);
  EXPECT_GT(rig.loop().counters().metrics_dropped, 0u);
  EXPECT_TRUE(rig.loop().drive_disabled());
}

// The stop-performance monitor's part of the cycle (the state model): a
// braking followed to rest, its record queued, region margins applied.
TEST(ControlLoopAllocations, TheStopMonitorsPartOfTheCycleAllocatesNothing) {
  testing::LoopRig rig([](YAML::Node& root) {
    root["safe_distance"]["model"] = "state";
    root["safe_distance"]["file"] = testing::source_path("config/safe-distance.yaml");
  });
  StopChannels& ch = rig.loop().stop_channels();
  ASSERT_TRUE(ch.margins.try_push({3, 0.004, 0}));
  ASSERT_TRUE(ch.margins.try_push({5, 0.002, 0}));
  TimeNs now = 0;
  std::size_t allocations = 0;
  {
    craned::testing::AllocationScope scope;
    for (int i = 0; i < 1000; ++i) {
      rig.loop().step(now);
      now += rig.period_ns();
      consume(rig, [](const CycleRecord&) {});
    }
    allocations = scope.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(rig.loop().counters().stops_recorded, 1u) << "the braking to the hold";
  EXPECT_EQ(rig.loop().counters().stop_margins_applied, 2u);
  StopItem item;
  EXPECT_TRUE(ch.items.try_pop(item));
}

TEST(ControlLoopAllocations, TheCounterSeesAnAllocation) {
  // The check above can fail: an allocation on this thread is counted.
  std::size_t n = 0;
  {
    craned::testing::AllocationScope scope;
    auto* p = new std::vector<int>(100);
    n = scope.count();
    delete p;
  }
  EXPECT_GE(n, 1u);
}

}  // namespace
}  // namespace craned::daemon
