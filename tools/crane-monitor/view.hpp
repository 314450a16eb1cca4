// crane-monitor's live view: what it shows, laid out for a terminal of any
// size from 40x12 up (80x24 is the reference), as plain lines. main.cpp
// draws them with ncurses; the layout itself has no terminal and no DDS in
// it, so tests check it directly (tests/tools/monitor_view_test.cpp) and
// under tmux (tests/tools/monitor_tmux_test.sh). Not real time.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "craned.h"  // craned_State, craned_Event (idlc from craned.idl)

namespace craned::monitor {

/// One line of the view and how to draw it.
struct ViewLine {
  enum class Style { kNormal, kTitle, kWarning, kAlarm };
  std::string text;  // at most the view's width, in bytes (ASCII only)
  Style style = Style::kNormal;
};

/// An event as the view lists it: the text and when it arrived.
struct SeenEvent {
  std::string time_text;  // "HH:MM:SS" (local time of arrival)
  craned_Event event;
};

/// Everything the view shows.
struct ViewModel {
  std::optional<craned_State> state;  ///< the newest sample (none yet: waiting)
  double state_age_s = 0.0;           ///< since it arrived
  double theta_max_rad = 0.02;        ///< the swing limit the bar is drawn against
  std::string crane_filter;           ///< --crane-id ("" every crane)
  std::uint32_t domain = 0;
  std::deque<SeenEvent> events;  ///< newest first, at most kMaxEvents
  static constexpr std::size_t kMaxEvents = 50;

  void add_event(const craned_Event& e, std::string time_text);
};

/// A state older than this is shown as stale (the loop publishes at 20 Hz).
inline constexpr double kStaleAfterS = 1.0;

/// The view for a terminal of `width` x `height` characters: exactly
/// `height` lines (the last ones may be empty), each at most `width` bytes.
/// Below 40x12 one line says the terminal is too small.
std::vector<ViewLine> render(const ViewModel& m, int width, int height);

/// `fraction` of a bar `cells` wide, as "[####    ]" with an optional
/// marker '|' at `marker` (0..1; < 0: none). A fraction above 1 (or NaN) is
/// drawn full with `over` at the end: '!' over a limit (the swing), '>'
/// beyond the scale (an obstacle far away).
std::string bar(double fraction, int cells, double marker = -1.0, char over = '!');

/// The names of the set bits of State.fault_flags ("none" when 0).
std::string fault_text(std::uint32_t flags);

}  // namespace craned::monitor
