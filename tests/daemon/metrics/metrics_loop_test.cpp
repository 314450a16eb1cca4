// The loop's side of the metrics: it pushes one MetricsRecord per cycle and
// never waits for the metrics thread. A queue nobody drains, and a metrics
// thread stalled in its poller, leave every cycle exactly as it is without
// metrics; the drops are counted, and the cumulative counts arrive complete
// with the next record after the stall.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "craned/metrics/metrics_service.hpp"
#include "exposition.hpp"
#include "loop_rig.hpp"

namespace craned::daemon {
namespace {

using testing::LoopRig;

constexpr std::size_t kQueue = 256;  // MetricsQueue's capacity

// What a cycle did, for comparing two runs (timing excluded: wall time).
void expect_same_cycles(const std::vector<CycleRecord>& a, const std::vector<CycleRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE("cycle " + std::to_string(i));
    EXPECT_EQ(a[i].mode, b[i].mode);
    EXPECT_EQ(a[i].x_m, b[i].x_m);
    EXPECT_EQ(a[i].theta_rad, b[i].theta_rad);
    EXPECT_EQ(a[i].force_n, b[i].force_n);
    EXPECT_EQ(a[i].fault_flags, b[i].fault_flags);
    EXPECT_EQ(a[i].braking_started, b[i].braking_started);
  }
}

TEST(MetricsLoop, AQueueNobodyDrainsDropsAndCountsAndTheCyclesAreUnchanged) {
  constexpr int kCycles = 400;  // the demo: GOTO 1.8 m, brakes in front of the person
  LoopRig plain;
  LoopRig with;
  MetricsQueue queue;
  with.loop().set_metrics_queue(&queue);
  for (int i = 0; i < kCycles; ++i) {
    plain.step();
    with.step();
  }
  expect_same_cycles(plain.records(), with.records());
  const LoopCounters& n = with.loop().counters();
  EXPECT_EQ(n.cycles, static_cast<std::uint64_t>(kCycles));
  EXPECT_EQ(n.metrics_dropped, kCycles - kQueue);
  EXPECT_EQ(plain.loop().counters().metrics_dropped, 0u) << "no queue, nothing dropped";
  // The queue holds the first cycles, in order, each with its own counts.
  MetricsRecord r;
  for (std::uint64_t c = 1; c <= kQueue; ++c) {
    ASSERT_TRUE(queue.try_pop(r));
    EXPECT_EQ(r.counters.cycles, c);
    EXPECT_EQ(r.mode, with.records()[c - 1].mode);
    EXPECT_EQ(r.fault_flags, with.records()[c - 1].fault_flags);
    EXPECT_EQ(r.exec_us, with.records()[c - 1].exec_us);
  }
  EXPECT_FALSE(queue.try_pop(r));
}

TEST(MetricsLoop, BrakeDecisionsAreCountedByReason) {
  LoopRig rig;
  ASSERT_TRUE(
      rig.step_until([](const CycleRecord& r) { return r.mode == safety::Mode::kHolding; }, 600));
  std::uint64_t started = 0;
  for (const CycleRecord& r : rig.records()) started += r.braking_started ? 1 : 0;
  const auto& b = rig.loop().counters().brake_decisions;
  EXPECT_GE(started, 1u);
  EXPECT_EQ(b[static_cast<std::size_t>(safety::BrakeReason::kObstacle)], started);
  EXPECT_EQ(b[static_cast<std::size_t>(safety::BrakeReason::kNone)], 0u);
  EXPECT_EQ(b[static_cast<std::size_t>(safety::BrakeReason::kStop)], 0u);
}

// The metrics thread stalls in its poller (as a slow DDS stats read or a
// scrape holding a histogram's lock would): the loop runs on unchanged, the
// queue overflows and counts it; once released the sink catches up with
// every count from the next record, a stale stream included.
TEST(MetricsLoop, AStalledMetricsThreadNeverHoldsTheLoopAndNoCountIsLost) {
  constexpr int kCycles = 400;
  LoopRig plain;
  LoopRig with;
  MetricsQueue queue;
  with.loop().set_metrics_queue(&queue);
  metrics::MetricsService service(queue, with.config().loop.period_s, std::chrono::milliseconds(1));
  std::mutex stall;
  std::atomic<bool> stalled{false};
  service.add_poller([&](metrics::MetricsSink&) {
    stalled = true;
    std::lock_guard<std::mutex> wait(stall);
  });
  std::unique_lock<std::mutex> hold(stall);
  service.start();
  for (int i = 0; i < 2000 && !stalled; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(stalled) << "the metrics thread reached its poller";
  for (int i = 0; i < kCycles; ++i) {
    if (i == 100) {  // the encoder goes silent for 20 cycles, both runs alike
      plain.encoder().inject_fault(drivers::sim::SensorFault::kStale);
      with.encoder().inject_fault(drivers::sim::SensorFault::kStale);
    }
    if (i == 120) {
      plain.encoder().inject_fault(drivers::sim::SensorFault::kNone);
      with.encoder().inject_fault(drivers::sim::SensorFault::kNone);
    }
    plain.step();
    with.step();
  }
  expect_same_cycles(plain.records(), with.records());
  const LoopCounters n = with.loop().counters();
  EXPECT_EQ(n.metrics_dropped, kCycles - kQueue);
  ASSERT_GT(n.swing_stale, 0u);
  ASSERT_EQ(n.faults_raised[0], 1u) << "swing_stale raised once";

  hold.unlock();  // the thread drains the queue; the next record carries every count
  for (int i = 0; i < 2000 && service.sink().records() < kQueue; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_EQ(service.sink().records(), kQueue);
  with.step();
  service.stop();
  const auto e = metrics::testing::parse_exposition(service.text());
  EXPECT_EQ(e.at("craned_cycles_total"), kCycles + 1.0);
  EXPECT_EQ(e.at("craned_queue_dropped_total{queue=\"metrics\"}"),
            static_cast<double>(kCycles - kQueue));
  EXPECT_EQ(e.at("craned_stale_samples_total{stream=\"swing_sensor\"}"),
            static_cast<double>(with.loop().counters().swing_stale));
  EXPECT_EQ(e.at("craned_faults_total{cause=\"swing_stale\"}"), 1.0);
  EXPECT_EQ(e.at("craned_cycle_latency_seconds_count"), kQueue + 1.0)
      << "the dropped records' timing is lost, and only that";
  EXPECT_EQ(e.at(std::string("craned_mode{mode=\"") +
                 safety::to_string(with.records().back().mode) + "\"}"),
            1.0);
}

}  // namespace
}  // namespace craned::daemon
