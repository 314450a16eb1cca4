#include "craned/dds/event_hub.hpp"

#include <stdexcept>

#include "craned/dds/participant.hpp"

namespace craned::dds {

EventHub::EventHub(EventQueue& loop_events, std::chrono::milliseconds poll)
    : loop_events_(loop_events), poll_(poll) {}

EventHub::~EventHub() {
  stop();
}

void EventHub::add_sink(EventSink& sink) {
  if (started_) throw std::logic_error("EventHub::add_sink after start");
  sinks_.push_back(&sink);
}

void EventHub::start() {
  if (started_) throw std::logic_error("EventHub::start called twice");
  started_ = true;
  thread_ = std::thread([this] { main(); });
}

void EventHub::stop() {
  if (!started_) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stop_) return;
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool EventHub::post(const EventRecord& e) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (posted_.size() >= kPostCapacity) {
      dropped_++;
      return false;
    }
    posted_.push_back(e);
  }
  cv_.notify_one();
  return true;
}

void EventHub::deliver(const EventRecord& e, std::uint64_t now_ns) {
  for (EventSink* s : sinks_) s->on_event(e, now_ns);
  delivered_++;
}

void EventHub::drain_once() {
  const std::uint64_t now = monotonic_ns();
  // The loop's first: what main posts after the loop ended (STOPPING) comes
  // after the loop's last events. (STARTED, posted before the loop runs, is
  // delivered at once: post() wakes the hub.)
  EventRecord e;
  while (loop_events_.try_pop(e)) deliver(e, now);
  std::deque<EventRecord> posted;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    posted.swap(posted_);
  }
  for (const EventRecord& p : posted) deliver(p, now);
  for (EventSink* s : sinks_) s->flush(now);
}

void EventHub::main() {
  for (;;) {
    drain_once();
    std::unique_lock<std::mutex> lock(mutex_);
    if (stop_) break;
    cv_.wait_for(lock, poll_, [this] { return stop_ || !posted_.empty(); });
  }
  drain_once();  // what came in while stopping
}

}  // namespace craned::dds
