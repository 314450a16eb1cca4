// systemd integration of craned: sd_notify(3) messages. Called from the
// daemon's main thread (never from the real-time thread). When the daemon is
// not started by systemd (no $NOTIFY_SOCKET) every call is a no-op that
// returns NotifyResult::kNotSupervised.
#pragma once

#include <chrono>
#include <optional>
#include <string_view>

namespace craned::service {

enum class NotifyResult {
  kSent,           ///< systemd received the message
  kNotSupervised,  ///< not run by systemd with Type=notify: nothing sent
  kFailed,         ///< sd_notify failed (logged by the caller if it cares)
};

/// READY=1: start-up is complete (configuration read, drivers up, loop running).
NotifyResult notify_ready();
/// STATUS=<text>: one line shown by `systemctl status` (newlines become spaces).
NotifyResult notify_status(std::string_view text);
/// STOPPING=1: shutdown has begun.
NotifyResult notify_stopping();
/// WATCHDOG=1: keep-alive; send it only when WatchdogGate says so.
NotifyResult notify_watchdog();

/// The unit's watchdog timeout (WatchdogSec=, passed as $WATCHDOG_USEC for
/// this process), or nothing when the watchdog is off.
std::optional<std::chrono::microseconds> watchdog_timeout();

}  // namespace craned::service
