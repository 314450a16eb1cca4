#include "craned/dds/journal.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>

#include "craned/dds/participant.hpp"

namespace craned::dds {
namespace {

std::string fmt3(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

std::string at_state(const EventRecord& e) {
  return "x = " + fmt3(e.x_m) + " m, v = " + fmt3(e.v_mps) + " m/s";
}

std::string command_of(const EventRecord& e) {
  return "#" + std::to_string(e.command_sequence) + " from \"" +
         sanitized(text_view(e.command_sender), kIdMaxLength + 1) + "\"";
}

std::string reason_of(const EventRecord& e) {
  return sanitized(text_view(e.reason), kReasonMaxLength + 1);
}

std::size_t index(EventKind k) {
  const auto i = static_cast<std::size_t>(k);
  return i < static_cast<std::size_t>(kEventKinds) ? i : 0;
}

}  // namespace

JournalSink::JournalSink(JournalLimits limits, Writer write)
    : limits_(limits), write_(std::move(write)) {
  if (!write_) {
    write_ = [](spdlog::level::level_enum lvl, const std::string& text) {
      spdlog::log(lvl, "{}", text);
    };
  }
}

spdlog::level::level_enum JournalSink::level(const EventRecord& e) {
  switch (e.kind) {
    case EventKind::kModeChange:
      return e.mode_to == Mode::kFault || e.mode_to == Mode::kEstop ? spdlog::level::warn
                                                                    : spdlog::level::info;
    case EventKind::kFault:
    case EventKind::kUnavoidable:
    case EventKind::kCraneIdConflict:
      return spdlog::level::err;
    case EventKind::kStopShort:
    case EventKind::kStopLate:
      return spdlog::level::warn;
    case EventKind::kStopHistoryError:
      return spdlog::level::err;
    case EventKind::kStopReport:
      return spdlog::level::info;
    case EventKind::kFaultInputsClear:
    case EventKind::kBrakeDecision:
    case EventKind::kOverrun:
    case EventKind::kCommandRefused:
    case EventKind::kCommandRejected:
      return spdlog::level::warn;
    case EventKind::kInfo:
    case EventKind::kStarted:
    case EventKind::kStopping:
    case EventKind::kCommandApplied:
      return spdlog::level::info;
  }
  return spdlog::level::info;
}

std::string JournalSink::line(const EventRecord& e) {
  switch (e.kind) {
    case EventKind::kInfo:
    case EventKind::kStarted:
    case EventKind::kStopping:
      return reason_of(e) + " (mode " + to_string(e.mode_to) + ")";
    case EventKind::kModeChange:
      return std::string("mode ") + to_string(e.mode_from) + " -> " + to_string(e.mode_to) +
             " at " + at_state(e);
    case EventKind::kFault:
      return "fault: " + reason_of(e) + " (mode " + to_string(e.mode_from) + ", " + at_state(e) +
             ")";
    case EventKind::kFaultInputsClear:
      return "fault inputs clear (" + reason_of(e) + "); mode " + to_string(e.mode_to) +
             (e.mode_to == Mode::kFault ? " stays latched until RESET" : "");
    case EventKind::kBrakeDecision:
      return "brake decision: obstacle at " + fmt3(e.value) + " m inside the danger zone of " +
             fmt3(e.zone_length_m) + " m, " + at_state(e);
    case EventKind::kUnavoidable:
      return "obstacle unavoidable: predicted impact at " + fmt3(e.value) + " m/s, obstacle at " +
             fmt3(e.obstacle_distance_m) + " m, " + at_state(e);
    case EventKind::kOverrun:
      return "control cycle overran its period by " + fmt3(e.value * 1e3) + " ms (mode " +
             to_string(e.mode_to) + ")";
    case EventKind::kCommandApplied:
      return "command " + command_of(e) + ": " + reason_of(e) + " (" + to_string(e.mode_from) +
             " -> " + to_string(e.mode_to) + ")";
    case EventKind::kCommandRefused:
      return "command " + command_of(e) + ": " + reason_of(e) + " (mode " + to_string(e.mode_from) +
             ")";
    case EventKind::kCommandRejected:
      return "command " + command_of(e) + " rejected: " + reason_of(e);
    case EventKind::kCraneIdConflict:
      return "crane id conflict: " + reason_of(e);
    case EventKind::kStopReport:
      return "stop: " + reason_of(e);
    case EventKind::kStopShort:
      return "stop short: " + reason_of(e);
    case EventKind::kStopLate:
      return "stop late: " + reason_of(e);
    case EventKind::kStopHistoryError:
      return "stop history: " + reason_of(e);
  }
  return reason_of(e);
}

bool JournalSink::take_token(Budget& b, std::uint64_t now_ns) {
  if (b.tokens < 0.0) {
    b.tokens = limits_.burst;
    b.refilled_ns = now_ns;
  }
  const double dt = now_ns > b.refilled_ns ? static_cast<double>(now_ns - b.refilled_ns) * 1e-9 : 0;
  b.tokens = std::min(limits_.burst, b.tokens + dt * limits_.per_second);
  b.refilled_ns = now_ns;
  if (b.tokens < 1.0) return false;
  b.tokens -= 1.0;
  return true;
}

void JournalSink::emit(spdlog::level::level_enum lvl, const std::string& text) {
  write_(lvl, text);
  written_++;
}

void JournalSink::on_event(const EventRecord& e, std::uint64_t now_ns) {
  Budget& b = budgets_[index(e.kind)];
  const std::string text = line(e);
  const bool repeat = text == b.last_line &&
                      static_cast<double>(now_ns - b.last_ns) * 1e-9 < limits_.repeat_window_s;
  if (repeat || !take_token(b, now_ns)) {
    if (b.held == 0) b.held_since_ns = now_ns;
    b.held++;
    suppressed_++;
    return;
  }
  std::string out = text;
  if (b.held > 0) {
    out += " [" + std::to_string(b.held) + " more " + to_string(e.kind) + " events held back in " +
           fmt3(static_cast<double>(now_ns - b.held_since_ns) * 1e-9) + " s]";
    b.held = 0;
  }
  b.last_line = text;
  b.last_ns = now_ns;
  emit(level(e), out);
}

void JournalSink::flush(std::uint64_t now_ns) {
  for (std::size_t k = 0; k < budgets_.size(); ++k) {
    Budget& b = budgets_[k];
    if (b.held == 0) continue;
    // Report once the kind has been quiet for the repeat window, or its
    // budget is back; never more often than the budget allows.
    const bool quiet = static_cast<double>(now_ns - b.last_ns) * 1e-9 >= limits_.repeat_window_s;
    if (!quiet || !take_token(b, now_ns)) continue;
    emit(spdlog::level::warn,
         std::to_string(b.held) + " " + to_string(static_cast<EventKind>(k)) +
             " events held back in the last " +
             fmt3(static_cast<double>(now_ns - b.held_since_ns) * 1e-9) +
             " s (journal rate limit; every event is still on DDS craned/event)");
    b.held = 0;
    b.last_line.clear();
  }
}

}  // namespace craned::dds
