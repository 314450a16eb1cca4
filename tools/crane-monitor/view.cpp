#include "view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "craned/daemon/telemetry.hpp"
#include "craned/dds/json.hpp"
#include "craned/dds/records.hpp"

namespace craned::monitor {
namespace {

using Style = ViewLine::Style;

[[gnu::format(printf, 1, 2)]] std::string fmt(const char* format, ...) {
  char buf[64];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  return buf;
}

std::string clip(std::string s, int width) {
  if (static_cast<int>(s.size()) > width) s.resize(static_cast<std::size_t>(std::max(width, 0)));
  return s;
}

// "label   value": a label column of `label_w` characters.
std::string labelled(const char* label, int label_w, const std::string& value) {
  std::string s = label;
  if (static_cast<int>(s.size()) < label_w)
    s.append(static_cast<std::size_t>(label_w) - s.size(), ' ');
  return s + value;
}

template <std::size_t N>
std::string text_of(const char (&bounded)[N]) {
  return std::string(dds::text_view(bounded));
}

}  // namespace

void ViewModel::add_event(const craned_Event& e, std::string time_text) {
  events.push_front(SeenEvent{std::move(time_text), e});
  while (events.size() > kMaxEvents) events.pop_back();
}

std::string bar(double fraction, int cells, double marker, char over_mark) {
  cells = std::max(cells, 1);
  const bool over = !(fraction <= 1.0);  // also NaN: drawn as over the limit
  const double f = over ? 1.0 : std::max(fraction, 0.0);
  const int filled = static_cast<int>(std::lround(f * cells));
  std::string inner(static_cast<std::size_t>(cells), ' ');
  for (int i = 0; i < filled; ++i) inner[static_cast<std::size_t>(i)] = '#';
  if (marker >= 0.0 && marker <= 1.0) {
    const int at = std::min(cells - 1, static_cast<int>(std::lround(marker * (cells - 1))));
    inner[static_cast<std::size_t>(at)] = '|';
  }
  if (over) inner.back() = over_mark;
  return "[" + inner + "]";
}

std::string fault_text(std::uint32_t flags) {
  if (flags == 0) return "none";
  std::string out;
  for (int b = 0; b < 32; ++b) {
    const std::uint32_t bit = 1u << b;
    if ((flags & bit) == 0) continue;
    if (!out.empty()) out += ", ";
    out += b < daemon::kFaultFlagCount ? daemon::fault_flag_text(bit) : "bit " + std::to_string(b);
  }
  return out;
}

std::vector<ViewLine> render(const ViewModel& m, int width, int height) {
  std::vector<ViewLine> out;
  if (width < 40 || height < 12) {
    out.push_back({clip("crane-monitor: terminal too small (need 40x12)", width), Style::kAlarm});
    out.resize(static_cast<std::size_t>(std::max(height, 1)));
    return out;
  }
  const bool wide = width >= 100;
  const int label_w = wide ? 16 : 11;
  auto add = [&](std::string text, Style style = Style::kNormal) {
    if (static_cast<int>(out.size()) < height) out.push_back({clip(std::move(text), width), style});
  };

  // Title: crane, mode, cycle, overruns, data age.
  const std::string who = m.crane_filter.empty() ? "every crane" : m.crane_filter;
  if (!m.state) {
    add("crane-monitor  " + who + "  DDS domain " + std::to_string(m.domain) +
            "  waiting for craned/state ...",
        Style::kTitle);
  } else {
    const craned_State& s = *m.state;
    std::string title = text_of(s.crane_id) + "  " + dds::mode_name(s.mode) + "  cycle " +
                        std::to_string(s.cycle) + "  overruns " + std::to_string(s.overruns);
    if (wide) title += "  DDS domain " + std::to_string(m.domain);
    const bool stale = m.state_age_s > kStaleAfterS;
    if (stale) title += "  NO DATA FOR " + fmt("%.1f", m.state_age_s) + " s";
    const bool alarm = stale || s.mode == craned_MODE_FAULT || s.mode == craned_MODE_ESTOP;
    add(title, alarm ? Style::kAlarm : Style::kTitle);
  }
  add("");
  if (m.state) {
    const craned_State& s = *m.state;
    const std::string sep = wide ? "      " : "   ";
    add(labelled("position", label_w, fmt("%8.3f m", s.x_m)) + sep + "target " +
        fmt("%.3f m", s.target_m));
    add(labelled("speed", label_w, fmt("%8.3f m/s", s.v_mps)) + sep + "force " +
        fmt("%.2f N", s.force_n));
    // Swing against its limit: |theta| / theta_max.
    const std::string swing_num =
        fmt(" %.4f", std::fabs(s.theta_rad)) + " of " + fmt("%.4f rad", m.theta_max_rad);
    const int swing_cells = std::max(10, width - label_w - static_cast<int>(swing_num.size()) - 2);
    const double swing_f = std::fabs(s.theta_rad) / m.theta_max_rad;
    add(labelled("swing", label_w, bar(swing_f, swing_cells) + swing_num),
        swing_f > 1.0 ? Style::kAlarm : (swing_f > 0.8 ? Style::kWarning : Style::kNormal));
    // Obstacle distance against the zone, on a scale of twice the zone
    // (the zone's end is the marker in the middle of the bar).
    if (s.obstacle_present) {
      const double scale_m = std::max(2.0 * s.zone_length_m, 1e-3);
      const bool inside = s.obstacle_distance_m <= s.zone_length_m;
      const std::string num = fmt(" %.2f m", s.obstacle_distance_m) + ", zone " +
                              fmt("%.2f m", s.zone_length_m) + (inside ? " INSIDE" : "");
      const int cells = std::max(10, width - label_w - static_cast<int>(num.size()) - 2);
      add(labelled(
              "obstacle", label_w,
              bar(s.obstacle_distance_m / scale_m, cells, s.zone_length_m / scale_m, '>') + num),
          inside ? Style::kAlarm : Style::kNormal);
    } else {
      add(labelled("obstacle", label_w,
                   "none in the corridor; zone " + fmt("%.2f m", s.zone_length_m)));
    }
    add(labelled("stop at", label_w,
                 fmt("%8.3f m", s.predicted_reach_m) +
                     (s.in_envelope ? "  (payload reach if braking now)"
                                    : "  (reach if braking now; OUTSIDE the envelope)")),
        s.in_envelope ? Style::kNormal : Style::kWarning);
    add(labelled("estimate", label_w,
                 std::string(s.estimate_valid ? "valid" : "INVALID") + "   controller " +
                     (s.controller_ok ? "ok" : "FAILED") + "   cycle " +
                     fmt("%.0f us", s.solve_us)),
        s.estimate_valid && s.controller_ok ? Style::kNormal : Style::kAlarm);
    add(labelled("faults", label_w, fault_text(s.fault_flags)),
        s.fault_flags != 0 ? Style::kAlarm : Style::kNormal);
  }
  add("");
  add("last events (newest first)" + std::string(wide ? "   q: quit" : ""), Style::kTitle);
  for (const SeenEvent& se : m.events) {
    if (static_cast<int>(out.size()) >= height) break;
    const craned_Event& e = se.event;
    std::string line = se.time_text + " " + dds::event_kind_name(e.kind);
    if (e.mode_from != e.mode_to) {
      line += std::string(" ") + dds::mode_name(e.mode_from) + "->" + dds::mode_name(e.mode_to);
    }
    if (wide) line += fmt(" x=%.3f", e.x_m) + fmt(" v=%.3f", e.v_mps);
    const std::string reason = text_of(e.reason);
    if (!reason.empty()) line += "  " + reason;
    const bool bad = e.kind == craned_EVENT_FAULT || e.kind == craned_EVENT_CRANE_ID_CONFLICT ||
                     e.kind == craned_EVENT_COMMAND_REJECTED ||
                     e.kind == craned_EVENT_STOP_HISTORY_ERROR;
    add(line, bad ? Style::kAlarm : Style::kNormal);
  }
  out.resize(static_cast<std::size_t>(height));
  return out;
}

}  // namespace craned::monitor
