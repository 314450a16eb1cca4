// MetricsSink: turns what the control loop hands out (MetricsRecord, through
// the MetricsQueue), the events (dds::EventHub) and the DDS bridge's counters
// into Prometheus metrics in a prometheus::Registry. No HTTP here: the
// registry is served by MetricsService (metrics_service.hpp), and a test
// reads it with to_text() without a socket.
//
// Every count of the loop is cumulative in its record (LoopCounters), so the
// sink adds the difference to the last record it saw: a record dropped by a
// full queue loses no count, only its two histogram samples (counted in
// craned_queue_dropped_total{queue="metrics"}). docs/daemon.md lists every
// metric with its type, labels, unit and meaning.
//
// Threads: consume(), update_dds() and update_event_posts_dropped() on the
// metrics thread only; on_event() on the EventHub thread (it only increments
// counters created at construction: prometheus-cpp's counters are atomic);
// to_text() and the registry's Collect() from any thread. Never on the
// real-time thread (prometheus-cpp allocates and locks).
#pragma once

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "craned/daemon/metrics_record.hpp"
#include "craned/dds/bridge.hpp"
#include "craned/dds/event_hub.hpp"

namespace craned::metrics {

/// A Prometheus counter fed from a cumulative count (the loop's counters):
/// adds what the count grew by since the last update.
class CumulativeCounter {
 public:
  explicit CumulativeCounter(prometheus::Counter& counter) : counter_(&counter) {}
  void update(std::uint64_t total) {
    if (total > last_) counter_->Increment(static_cast<double>(total - last_));
    last_ = total;  // (a count never goes back within one process)
  }

 private:
  prometheus::Counter* counter_;
  std::uint64_t last_ = 0;
};

/// The bucket boundaries of both cycle histograms, seconds: 10 us .. 100 ms
/// in 1-2.5-5 steps, plus the loop's period (a cycle that took longer than
/// the period is then one bucket away).
std::vector<double> cycle_buckets_s(double period_s);

class MetricsSink : public dds::EventSink {
 public:
  /// Registers every metric in `registry` (which must outlive the sink);
  /// `period_s` is the loop's period (loop.period_s).
  MetricsSink(prometheus::Registry& registry, double period_s);

  /// One cycle's record (metrics thread).
  void consume(const daemon::MetricsRecord& r);
  /// The DDS bridge's counters (metrics thread; with DDS only).
  void update_dds(const dds::DdsBridgeStats& s);
  /// EventHub::dropped(): events the hub's post() queue could not take.
  void update_event_posts_dropped(std::uint64_t total);
  /// EventSink (EventHub thread): counts every event by kind.
  void on_event(const dds::EventRecord& e, std::uint64_t now_ns) override;

  /// Records consumed so far.
  std::uint64_t records() const { return records_.load(std::memory_order_relaxed); }

 private:
  prometheus::Histogram* latency_ = nullptr;
  prometheus::Histogram* exec_ = nullptr;
  std::vector<CumulativeCounter> loop_;  // one per series fed from LoopCounters ...
  std::vector<std::uint64_t (*)(const daemon::LoopCounters&)> getters_;  // ... and its count
  std::array<prometheus::Gauge*, 6> mode_{};
  prometheus::Gauge* homing_ = nullptr;
  std::array<prometheus::Gauge*, daemon::kFaultFlagCount> fault_input_{};
  std::vector<CumulativeCounter> dds_;
  std::vector<CumulativeCounter> event_posts_;
  std::array<prometheus::Counter*, dds::kEventKinds> events_{};
  std::atomic<std::uint64_t> records_{0};
};

/// The registry in Prometheus' text exposition format (what GET /metrics returns).
std::string to_text(prometheus::Registry& registry);

}  // namespace craned::metrics
