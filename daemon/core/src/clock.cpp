#include "craned/daemon/clock.hpp"

#include <cerrno>

namespace craned::daemon {

timespec to_timespec(TimeNs t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / drivers::kNsPerSecond);
  ts.tv_nsec = static_cast<long>(t_ns % drivers::kNsPerSecond);
  return ts;
}

TimeNs from_timespec(const timespec& ts) {
  return static_cast<TimeNs>(ts.tv_sec) * drivers::kNsPerSecond + ts.tv_nsec;
}

TimeNs monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return from_timespec(ts);
}

void MonotonicClock::sleep_until(TimeNs deadline_ns) {
  const timespec ts = to_timespec(deadline_ns);
  // clock_nanosleep returns the error number (not -1 and errno); EINTR: a
  // signal arrived, sleep again towards the same absolute deadline.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace craned::daemon
