// The time-driven logic of a CoLa A session, kept pure so that tests can step
// it with any clock: the start-up handshake, the reconnect back-off and the
// stale detector. Nothing here reads a clock, touches a socket or allocates.
//
//   StartupSequence  - I/O thread: which request to send next, which reply ends a step
//   ReconnectBackoff - I/O thread: when to try connecting again
//   StaleMonitor     - RT read(): has a new scan arrived recently enough
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "craned/drivers/types.hpp"

namespace craned::drivers::sick {

/// Start-up of an LMS1xx/TiM5xx, one request at a time:
///   sMN SetAccessMode 03 F4724744 -> sAN SetAccessMode 1
///   sMN LMCstartmeas              -> sAN LMCstartmeas 0
///   sRN STlms                     -> sRA STlms 7 ...  (else polled again)
///   sMN Run                       -> sAN Run 1
///   sEN LMDscandata 1             -> sEA LMDscandata 1   => kStreaming
/// `sFA <code>`, a refusing reply, a missing reply or a device that never gets
/// ready ends in kFailed with a reason.
class StartupSequence {
 public:
  enum class Step : std::uint8_t {
    kIdle,
    kSetAccessMode,
    kStartMeasurement,
    kWaitReady,
    kRun,
    kEnableScans,
    kStreaming,  ///< done: scans arrive as sSN LMDscandata
    kFailed,
  };

  struct Timing {
    TimeNs reply_timeout_ns = 2 * kNsPerSecond;        ///< per request
    TimeNs ready_poll_interval_ns = kNsPerSecond / 2;  ///< between sRN STlms polls
    TimeNs ready_timeout_ns = 30 * kNsPerSecond;       ///< from the first STlms poll
  };

  explicit StartupSequence(Timing timing) : timing_(timing) {}

  /// Begins a new handshake (after every connect).
  void start(TimeNs now);
  /// Checks the deadlines and returns the request (payload, no STX/ETX) to
  /// send now, if one is due. Each request is returned once.
  std::optional<std::string_view> poll(TimeNs now);
  /// A telegram from the device. Telegrams that are not the awaited reply
  /// (e.g. scans still streaming from an earlier session) are ignored.
  void on_telegram(std::string_view payload, TimeNs now);

  Step step() const { return step_; }
  bool done() const { return step_ == Step::kStreaming; }
  bool failed() const { return step_ == Step::kFailed; }
  /// Why it failed (a literal), "" otherwise.
  const char* failure() const { return failure_; }
  /// The code of an `sFA` error reply, if that was the failure.
  std::optional<std::uint32_t> device_error() const { return device_error_; }
  int ready_polls() const { return ready_polls_; }
  std::uint64_t ignored_telegrams() const { return ignored_; }

 private:
  void enter(Step step, TimeNs now);
  void fail(const char* why);

  Timing timing_;
  Step step_ = Step::kIdle;
  bool request_due_ = false;
  TimeNs due_at_ = 0;   ///< when the current request is to be sent
  TimeNs sent_at_ = 0;  ///< when it was sent (reply deadline from here)
  bool awaiting_reply_ = false;
  TimeNs ready_since_ = 0;
  int ready_polls_ = 0;
  const char* failure_ = "";
  std::optional<std::uint32_t> device_error_;
  std::uint64_t ignored_ = 0;
};

const char* to_string(StartupSequence::Step step);

/// Exponential back-off between connection attempts: min, 2 min, 4 min, ...
/// capped at max; back to min once a session delivered a scan.
class ReconnectBackoff {
 public:
  ReconnectBackoff(TimeNs min_ns, TimeNs max_ns);
  /// An attempt or a session failed at `now`: returns when to try again.
  TimeNs on_failure(TimeNs now);
  /// The session worked (delivered a scan): the next failure waits min again.
  void on_success();
  TimeNs next_delay_ns() const { return next_ns_; }
  int failures_in_a_row() const { return failures_; }

 private:
  TimeNs min_ns_;
  TimeNs max_ns_;
  TimeNs next_ns_;
  int failures_ = 0;
};

/// "No new scan within stale_after": stale until the next one arrives.
/// Stale from the start (nothing seen yet); stale_events counts only
/// fresh -> stale transitions.
class StaleMonitor {
 public:
  explicit StaleMonitor(TimeNs stale_after_ns) : stale_after_ns_(stale_after_ns) {}
  void on_new_sample(TimeNs now);
  /// Re-evaluates at `now` and returns stale().
  bool update(TimeNs now);
  bool stale() const { return stale_; }
  std::uint64_t stale_events() const { return stale_events_; }

 private:
  TimeNs stale_after_ns_;
  TimeNs last_ns_ = 0;
  bool seen_ = false;
  bool stale_ = true;
  std::uint64_t stale_events_ = 0;
};

}  // namespace craned::drivers::sick
