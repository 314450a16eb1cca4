#include "craned/service/notify.hpp"

#include <systemd/sd-daemon.h>

#include <string>

namespace craned::service {
namespace {

NotifyResult send(const std::string& message) {
  const int rc = sd_notify(0, message.c_str());
  if (rc > 0) return NotifyResult::kSent;
  if (rc == 0) return NotifyResult::kNotSupervised;
  return NotifyResult::kFailed;
}

}  // namespace

NotifyResult notify_ready() {
  return send("READY=1");
}

NotifyResult notify_status(std::string_view text) {
  std::string message = "STATUS=";
  for (const char c : text) message += (c == '\n' || c == '\r') ? ' ' : c;
  return send(message);
}

NotifyResult notify_stopping() {
  return send("STOPPING=1");
}

NotifyResult notify_watchdog() {
  return send("WATCHDOG=1");
}

std::optional<std::chrono::microseconds> watchdog_timeout() {
  uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    return std::chrono::microseconds(static_cast<std::int64_t>(usec));
  }
  return std::nullopt;
}

}  // namespace craned::service
