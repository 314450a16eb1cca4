// crane-monitor's live view (tools/crane-monitor/view.hpp): at 80x24 and
// other sizes every line fits, the values of the sample are where an
// operator looks for them, the bars measure what they say, and a stale or
// faulted state is flagged.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

#include "view.hpp"

namespace craned::monitor {
namespace {

using ::testing::HasSubstr;

craned_State moving_state() {
  craned_State s{};
  std::strcpy(s.crane_id, "crane-7");
  s.cycle = 1234;
  s.mode = craned_MODE_MOVING;
  s.x_m = 0.8126;
  s.v_mps = 0.2875;
  s.theta_rad = -0.015;
  s.estimate_valid = true;
  s.force_n = 3.25;
  s.obstacle_present = true;
  s.obstacle_distance_m = 0.9;
  s.zone_length_m = 0.45;
  s.predicted_reach_m = 1.2626;
  s.in_envelope = true;
  s.target_m = 1.8;
  s.controller_ok = true;
  s.solve_us = 120.0;
  return s;
}

std::string joined(const std::vector<ViewLine>& lines) {
  std::string all;
  for (const auto& l : lines) all += l.text + "\n";
  return all;
}

const ViewLine* line_with(const std::vector<ViewLine>& lines, const std::string& what) {
  for (const auto& l : lines) {
    if (l.text.find(what) != std::string::npos) return &l;
  }
  return nullptr;
}

TEST(MonitorView, EveryLineFitsTheTerminalAtEverySize) {
  ViewModel m;
  m.state = moving_state();
  craned_Event e{};
  e.kind = craned_EVENT_BRAKE_DECISION;
  e.mode_from = craned_MODE_MOVING;
  e.mode_to = craned_MODE_BRAKING;
  std::strcpy(e.reason,
              "obstacle at 0.50 m inside the danger zone of 0.55 m, and more text to cut");
  for (int i = 0; i < 60; ++i) m.add_event(e, "12:00:00");
  EXPECT_EQ(m.events.size(), ViewModel::kMaxEvents);
  for (const auto& [w, h] : {std::pair{80, 24}, {40, 12}, {60, 20}, {132, 43}, {200, 60}}) {
    const auto lines = render(m, w, h);
    ASSERT_EQ(static_cast<int>(lines.size()), h) << w << "x" << h;
    for (const auto& l : lines) EXPECT_LE(static_cast<int>(l.text.size()), w) << l.text;
    // The events fill the rest of the screen.
    EXPECT_FALSE(lines.back().text.empty()) << w << "x" << h;
  }
  const auto small = render(m, 39, 24);
  EXPECT_THAT(small.front().text, HasSubstr("too small"));
}

TEST(MonitorView, ShowsTheSampleWhereTheOperatorLooks) {
  ViewModel m;
  m.state = moving_state();
  m.theta_max_rad = 0.02;
  const auto lines = render(m, 80, 24);
  const std::string all = joined(lines);
  EXPECT_THAT(lines[0].text, HasSubstr("crane-7  MOVING  cycle 1234"));
  EXPECT_THAT(all, HasSubstr("   0.813 m"));
  EXPECT_THAT(all, HasSubstr("target 1.800 m"));
  EXPECT_THAT(all, HasSubstr("   0.287 m/s"));  // 0.2875 at %.3f
  EXPECT_THAT(all, HasSubstr(" 0.0150 of 0.0200 rad"));
  EXPECT_THAT(all, HasSubstr(" 0.90 m, zone 0.45 m"));
  EXPECT_THAT(all, HasSubstr("   1.263 m  (payload reach if braking now)"));
  EXPECT_THAT(all, HasSubstr("faults     none"));
  EXPECT_EQ(line_with(lines, "zone 0.45 m")->style, ViewLine::Style::kNormal);
  // Outside the learned envelope: said, in a line that still fits 80 columns.
  m.state->in_envelope = false;
  const ViewLine* stop = line_with(render(m, 80, 24), "OUTSIDE the envelope)");
  ASSERT_NE(stop, nullptr);
  EXPECT_EQ(stop->style, ViewLine::Style::kWarning);
}

TEST(MonitorView, BarsMeasureTheirFraction) {
  EXPECT_EQ(bar(0.0, 10), "[          ]");
  EXPECT_EQ(bar(0.5, 10), "[#####     ]");
  EXPECT_EQ(bar(1.0, 10), "[##########]");
  EXPECT_EQ(bar(1.5, 10), "[#########!]");
  EXPECT_EQ(bar(std::nan(""), 4), "[###!]");
  EXPECT_EQ(bar(0.2, 11, 0.5), "[##   |     ]");
  EXPECT_EQ(bar(3.0, 6, 0.5, '>'), "[###|#>]");  // an obstacle beyond the scale, the zone marked
  // The swing bar of a 75 % swing is three quarters full, at any width.
  ViewModel m;
  m.state = moving_state();
  for (int w : {80, 120}) {
    const std::string line = line_with(render(m, w, 24), " of 0.0200 rad")->text;
    const auto open = line.find('['), close = line.find(']');
    const std::string inner = line.substr(open + 1, close - open - 1);
    const double filled = static_cast<double>(std::count(inner.begin(), inner.end(), '#'));
    EXPECT_NEAR(filled / static_cast<double>(inner.size()), 0.75, 1.0 / inner.size()) << line;
  }
}

TEST(MonitorView, AnObstacleInsideTheZoneAFaultAndStaleDataAreAlarms) {
  ViewModel m;
  craned_State s = moving_state();
  s.obstacle_distance_m = 0.4;  // inside the 0.45 m zone
  s.fault_flags = 0b1001;       // swing sensor stale, drive feedback stale
  s.mode = craned_MODE_FAULT;
  m.state = s;
  m.state_age_s = 2.5;
  const auto lines = render(m, 80, 24);
  EXPECT_EQ(lines[0].style, ViewLine::Style::kAlarm);
  EXPECT_THAT(lines[0].text, HasSubstr("NO DATA FOR 2.5 s"));
  const ViewLine* obstacle = line_with(lines, "INSIDE");
  ASSERT_NE(obstacle, nullptr);
  EXPECT_EQ(obstacle->style, ViewLine::Style::kAlarm);
  const ViewLine* faults = line_with(lines, "faults");
  ASSERT_NE(faults, nullptr);
  EXPECT_EQ(faults->style, ViewLine::Style::kAlarm);
  EXPECT_EQ(fault_text(0b1001), "swing sensor stale, " + fault_text(0b1000));
  EXPECT_NE(fault_text(0b1000), "none");
  EXPECT_EQ(fault_text(0), "none");
}

TEST(MonitorView, WaitsForTheFirstSample) {
  ViewModel m;
  m.domain = 210;
  const auto lines = render(m, 80, 24);
  EXPECT_THAT(lines[0].text, HasSubstr("DDS domain 210  waiting for craned/state"));
}

}  // namespace
}  // namespace craned::monitor
