#include "craned/service/watchdog_gate.hpp"

#include <stdexcept>
#include <string>

namespace craned::service {

WatchdogGate::WatchdogGate(std::chrono::nanoseconds timeout, std::uint64_t initial_cycle)
    : period_ns_(timeout.count() / 4), pinged_cycle_(initial_cycle) {
  if (timeout.count() <= 0) {
    throw std::invalid_argument("watchdog timeout = " + std::to_string(timeout.count()) +
                                " ns: must be > 0");
  }
}

bool WatchdogGate::should_ping(std::uint64_t cycle, std::int64_t now_ns) {
  if (cycle == pinged_cycle_) return false;  // the loop has not advanced since the last ping
  if (pinged_at_ns_ && now_ns - *pinged_at_ns_ < period_ns_) return false;  // not due yet
  pinged_cycle_ = cycle;
  pinged_at_ns_ = now_ns;
  return true;
}

}  // namespace craned::service
