// The release times of a periodic task on absolute deadlines, with overrun
// accounting. The loop does
//
//   clock.sleep_until(schedule.deadline());
//   latency = clock.now() - schedule.deadline();
//   ... one cycle ...
//   schedule.finish_cycle(clock.now());
//
// finish_cycle() advances the deadline by one period (next += period). When
// the cycle ended after that next deadline, the cycle overran: the overrun is
// counted and the deadline re-synchronised to the first release on the period
// grid that is still ahead, so the loop never runs a burst of catch-up cycles.
//
// Pure arithmetic on times given by the caller; real-time safe.
#pragma once

#include <cstdint>

#include "craned/drivers/types.hpp"

namespace craned::daemon {

using drivers::TimeNs;

class PeriodicSchedule {
 public:
  PeriodicSchedule(TimeNs period_ns, TimeNs first_deadline_ns)
      : period_ns_(period_ns), deadline_ns_(first_deadline_ns) {}

  TimeNs deadline() const { return deadline_ns_; }
  TimeNs period() const { return period_ns_; }

  /// Ends the cycle released at deadline() that finished at `end_ns`.
  /// Returns true when it overran (ended after the next release).
  bool finish_cycle(TimeNs end_ns) {
    deadline_ns_ += period_ns_;
    if (end_ns <= deadline_ns_) {
      consecutive_overruns_ = 0;
      return false;
    }
    // Missed one or more releases: skip them, stay on the grid.
    const TimeNs missed = (end_ns - deadline_ns_) / period_ns_ + 1;
    deadline_ns_ += missed * period_ns_;
    skipped_releases_ += static_cast<std::uint64_t>(missed);
    ++overruns_;
    ++consecutive_overruns_;
    return true;
  }

  /// Cycles that ended after the next release.
  std::uint64_t overruns() const { return overruns_; }
  /// Overruns in a row up to the last cycle (0 after a cycle on time).
  int consecutive_overruns() const { return consecutive_overruns_; }
  /// Releases that were skipped by re-synchronisation.
  std::uint64_t skipped_releases() const { return skipped_releases_; }

 private:
  TimeNs period_ns_;
  TimeNs deadline_ns_;
  std::uint64_t overruns_ = 0;
  std::uint64_t skipped_releases_ = 0;
  int consecutive_overruns_ = 0;
};

}  // namespace craned::daemon
