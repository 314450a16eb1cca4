// The loop's clock: where "now" comes from and how the control thread waits
// for its next deadline. Two implementations run the same cycle code:
//
//   MonotonicClock  CLOCK_MONOTONIC, clock_nanosleep(TIMER_ABSTIME) (--clock real)
//   SimulatedClock  time jumps to the deadline, nothing sleeps (--clock sim, tests)
//
// Threads: the control thread calls now() and sleep_until(); both are
// real-time safe (no allocation, no locks).
#pragma once

#include <time.h>

#include "craned/drivers/types.hpp"

namespace craned::daemon {

using drivers::TimeNs;

class LoopClock {
 public:
  virtual ~LoopClock() = default;
  virtual TimeNs now() = 0;
  /// Returns at or after the absolute time `deadline_ns` (at once when it has
  /// already passed).
  virtual void sleep_until(TimeNs deadline_ns) = 0;
  /// True when sleep_until() really waits (wake-up latency means something).
  virtual bool is_real_time() const = 0;
};

/// CLOCK_MONOTONIC in nanoseconds.
TimeNs monotonic_now_ns();
timespec to_timespec(TimeNs t_ns);
TimeNs from_timespec(const timespec& ts);

class MonotonicClock final : public LoopClock {
 public:
  TimeNs now() override { return monotonic_now_ns(); }
  /// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME); resumed after EINTR.
  void sleep_until(TimeNs deadline_ns) override;
  bool is_real_time() const override { return true; }
};

/// Simulated time: sleep_until() moves the time to the deadline; advance()
/// lets a test make a cycle "take" some time (to provoke overruns).
class SimulatedClock final : public LoopClock {
 public:
  explicit SimulatedClock(TimeNs start_ns = 0) : now_ns_(start_ns) {}
  TimeNs now() override { return now_ns_; }
  void sleep_until(TimeNs deadline_ns) override {
    if (deadline_ns > now_ns_) now_ns_ = deadline_ns;
  }
  bool is_real_time() const override { return false; }
  void advance(TimeNs dt_ns) { now_ns_ += dt_ns; }

 private:
  TimeNs now_ns_;
};

}  // namespace craned::daemon
