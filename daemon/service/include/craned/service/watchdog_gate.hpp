// WatchdogGate decides when craned may tell systemd "WATCHDOG=1": only while
// the real-time loop's cycle counter advances. If the loop stalls (stuck in a
// driver, deadlocked, starved) the pings stop and systemd kills and restarts
// the service after WatchdogSec. Pure logic, the time is passed in; called
// from the main thread, which reads the loop's cycle counter (an atomic).
//
//   WatchdogGate gate(*service::watchdog_timeout(), loop.cycle());
//   every 100 ms:  if (gate.should_ping(loop.cycle(), now_ns)) notify_watchdog();
//
// A ping is due when the cycle counter differs from its value at the previous
// ping (the first ping: from `initial_cycle`) and at least `timeout / 4` has
// passed since the previous ping. So a healthy loop is pinged four times per
// timeout (systemd asks for at least twice), and a stalled one is killed at
// most 1.25 * timeout (plus the caller's polling interval) after it stalled.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>

namespace craned::service {

class WatchdogGate {
 public:
  /// `timeout` is the unit's WatchdogSec (must be > 0); `initial_cycle` the
  /// loop's cycle counter now (a loop that never advances never pings).
  WatchdogGate(std::chrono::nanoseconds timeout, std::uint64_t initial_cycle);

  /// True when WATCHDOG=1 should be sent now; the caller sends it. `now_ns`
  /// on a monotonic clock.
  bool should_ping(std::uint64_t cycle, std::int64_t now_ns);

  /// Time between pings of a healthy loop (timeout / 4).
  std::chrono::nanoseconds ping_period() const { return std::chrono::nanoseconds(period_ns_); }

 private:
  std::int64_t period_ns_;
  std::uint64_t pinged_cycle_;
  std::optional<std::int64_t> pinged_at_ns_;
};

}  // namespace craned::service
