// EventHub: the one non-real-time thread that takes every event of the daemon
// and fans it out to its sinks, in order: the journal (JournalSink, always,
// also with --no-dds), the DDS publisher (DdsBridge, when DDS runs) and later
// the recorder.
//
//   source                                   how
//   real-time loop (events, command verdicts) RtChannels::events (SpscQueue)
//   DdsBridge command reader (rejections),    post() (any thread but the
//   conflicts, main (STARTED, STOPPING)        real-time one; bounded, mutex)
//
// The hub wakes every `poll` (the loop's queue cannot wake it) or at once on
// post(). stop() delivers what is still queued, then joins. Sinks are called
// on the hub thread only, so a sink needs no lock of its own.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "craned/dds/records.hpp"

namespace craned::dds {

/// Receives every event, on the hub thread.
class EventSink {
 public:
  virtual ~EventSink() = default;
  /// `now_ns`: CLOCK_MONOTONIC when the hub delivers it (the event's own
  /// stamp_ns may be simulated time).
  virtual void on_event(const EventRecord& e, std::uint64_t now_ns) = 0;
  /// Called after every batch and at stop (e.g. to report suppressed lines).
  virtual void flush(std::uint64_t /*now_ns*/) {}
};

/// Where non-real-time threads put their events.
class EventPoster {
 public:
  virtual ~EventPoster() = default;
  /// Thread-safe, never blocks for long; false when the event was dropped.
  virtual bool post(const EventRecord& e) = 0;
};

class EventHub : public EventPoster {
 public:
  static constexpr std::size_t kPostCapacity = 1024;

  /// `loop_events` (RtChannels::events) must outlive the hub.
  explicit EventHub(EventQueue& loop_events,
                    std::chrono::milliseconds poll = std::chrono::milliseconds(5));
  ~EventHub() override;
  EventHub(const EventHub&) = delete;
  EventHub& operator=(const EventHub&) = delete;

  /// Before start(). `sink` must outlive the hub (or stop()).
  void add_sink(EventSink& sink);
  void start();
  /// Delivers everything still queued, flushes the sinks and joins. Idempotent.
  void stop();

  bool post(const EventRecord& e) override;

  /// Events handed to the sinks / dropped because post()'s queue was full.
  std::uint64_t delivered() const { return delivered_.load(); }
  std::uint64_t dropped() const { return dropped_.load(); }

  /// Delivers what is queued now, on the calling thread (tests; not while started).
  void drain_once();

 private:
  void main();
  void deliver(const EventRecord& e, std::uint64_t now_ns);

  EventQueue& loop_events_;
  std::chrono::milliseconds poll_;
  std::vector<EventSink*> sinks_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<EventRecord> posted_;  // guarded by mutex_
  bool stop_ = false;               // guarded by mutex_
  bool started_ = false;
  std::thread thread_;
  std::atomic<std::uint64_t> delivered_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace craned::dds
