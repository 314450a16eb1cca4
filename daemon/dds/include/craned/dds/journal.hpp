// JournalSink: the daemon's story in the journal, written from the EventHub
// thread (never the real-time one), for every event:
//
//   event                     level   line (example)
//   STARTED, STOPPING, INFO   info    craned started ...
//   MODE_CHANGE               info    mode IDLE -> MOVING at x = 0.000 m, v = 0.000 m/s
//     ... into FAULT or ESTOP warn
//   FAULT                     error   fault: drive feedback stale (mode MOVING, x = ..)
//   FAULT_INPUTS_CLEAR        warn    fault inputs clear; FAULT stays latched until RESET
//   BRAKE_DECISION            warn    brake decision: obstacle at 1.23 m inside the danger
//                                     zone of 1.50 m, v = 0.300 m/s, x = 0.45 m
//   UNAVOIDABLE               error   obstacle unavoidable: predicted impact at 0.12 m/s ...
//   OVERRUN                   warn    control cycle overran its period by 3.2 ms
//   COMMAND_APPLIED           info    command GOTO #17 from alice applied: ...
//   COMMAND_REFUSED           warn    command #18 from alice: RESUME refused: ...
//   COMMAND_REJECTED          warn    command #19 from "x\x1b": rejected: sequence = ...
//   CRANE_ID_CONFLICT         error   another participant writes craned/state ...
//
// A flood cannot fill the disk: every kind has its own budget (a burst of
// `burst` lines, then `per_second` lines a second); a line equal to the last
// one of its kind within `repeat_window_s` is counted, not written. What was
// held back is reported once, with the count, by the next line of that kind
// or by flush() once the budget is back. Sender text is sanitized (no newline
// or ESC reaches the journal).
#pragma once

#include <spdlog/common.h>

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "craned/dds/event_hub.hpp"

namespace craned::dds {

struct JournalLimits {
  double burst = 20.0;          ///< lines of one kind written at once
  double per_second = 1.0;      ///< then this many a second
  double repeat_window_s = 10;  ///< an identical line within this is counted, not written
};

class JournalSink : public EventSink {
 public:
  using Writer = std::function<void(spdlog::level::level_enum, const std::string&)>;

  /// `write`: where lines go (default: spdlog's default logger).
  explicit JournalSink(JournalLimits limits = {}, Writer write = {});

  void on_event(const EventRecord& e, std::uint64_t now_ns) override;
  void flush(std::uint64_t now_ns) override;

  /// The line and level for one event (no limiting).
  static std::string line(const EventRecord& e);
  static spdlog::level::level_enum level(const EventRecord& e);

  std::uint64_t written() const { return written_; }
  std::uint64_t suppressed() const { return suppressed_; }

 private:
  struct Budget {
    double tokens = -1.0;  // < 0: not used yet (full)
    std::uint64_t refilled_ns = 0;
    std::uint64_t held = 0;  // lines held back since the last report
    std::uint64_t held_since_ns = 0;
    std::string last_line;
    std::uint64_t last_ns = 0;
  };

  bool take_token(Budget& b, std::uint64_t now_ns);
  void emit(spdlog::level::level_enum lvl, const std::string& text);

  JournalLimits limits_;
  Writer write_;
  std::array<Budget, kEventKinds> budgets_{};
  std::uint64_t written_ = 0;
  std::uint64_t suppressed_ = 0;
};

}  // namespace craned::dds
