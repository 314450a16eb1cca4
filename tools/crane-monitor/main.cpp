// crane-monitor: a live view of craned/state and craned/event.
//
//   crane-monitor [--domain N] [--crane-id ID] [--dds-config FILE] [--security DIR]
//                 [--json] [--field NAME ...] [--rate HZ] [--once] [--timeout S]
//                 [--theta-max RAD] [--lines]
//
// Reads the partition craned/ID (--crane-id) or every craned/* partition.
// --security DIR: an identity folder of tools/craned-pki (monitor or
// operator): only then does it see a craned that runs with DDS Security, and
// then only craned participants the CAs vouch for.
//
// On a terminal (default): a full-screen ncurses view in the manner of htop
// (view.hpp: mode, position, speed, swing against --theta-max as a bar,
// obstacle distance against the danger zone as a bar, predicted stop,
// faults, the last events), laid out for the terminal's size (40x12 up;
// 80x24 the reference), redrawn on every state sample (at most --rate per
// second, default 10) and on a resize; q quits. A state older than 1 s is
// flagged NO DATA.
// --lines, or stdout not a terminal: one text line per sample.
// --json: one JSON object per line, each with a "type": {"type":"state",
// ...the State fields...} and {"type":"event", ...the Event fields...}.
// --field NAME (repeatable, or comma-separated): state samples carry only
// these State fields (after "type"), in --json and line output.
// --rate HZ: at most HZ state samples per second are printed (events always).
// --once: print the first state sample (no events) and exit 0.
// --timeout S: exit 1 when no state sample arrives for S seconds (default 10
// with --once, else 0 = wait for ever).
// Exit codes: 0 ok, 1 timeout, 2 bad arguments or DDS configuration, 4 DDS error.
#include <curses.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "craned.h"
#include "craned/dds/json.hpp"
#include "craned/dds/participant.hpp"
#include "craned/dds/records.hpp"
#include "craned/tools/cli.hpp"
#include "view.hpp"

namespace {

using namespace craned::dds;

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) {
  g_interrupted = 1;
}

std::string state_line(const craned_State& s) {
  char obstacle[32] = "none";
  if (s.obstacle_present) std::snprintf(obstacle, sizeof obstacle, "%.2f m", s.obstacle_distance_m);
  char buf[384];
  std::snprintf(buf, sizeof buf,
                "%.*s #%llu %-7s x=%7.3f m  v=%6.3f m/s  theta=%7.4f rad  theta'=%7.4f rad/s  "
                "F=%6.2f N  obstacle=%s  reach=%.2f m  zone=%.2f m  target=%.3f m  solve=%.0f us  "
                "overruns=%llu",
                static_cast<int>(text_view(s.crane_id).size()), s.crane_id,
                static_cast<unsigned long long>(s.cycle), mode_name(s.mode), s.x_m, s.v_mps,
                s.theta_rad, s.theta_dot_radps, s.force_n, obstacle, s.predicted_reach_m,
                s.zone_length_m, s.target_m, s.solve_us,
                static_cast<unsigned long long>(s.overruns));
  return buf;
}

std::string event_line(const craned_Event& e) {
  char buf[384];
  std::snprintf(buf, sizeof buf, "[event] %.*s #%u %s %s->%s x=%.3f m v=%.3f m/s value=%g  %.*s",
                static_cast<int>(text_view(e.crane_id).size()), e.crane_id, e.sequence,
                event_kind_name(e.kind), mode_name(e.mode_from), mode_name(e.mode_to), e.x_m,
                e.v_mps, e.value, static_cast<int>(text_view(e.reason).size()), e.reason);
  return buf;
}

struct Options {
  std::uint32_t domain = 0;
  std::string crane_id;  // empty: every crane
  std::string dds_config;
  std::string security_dir;
  bool json = false;
  bool once = false;
  bool lines = false;
  std::vector<std::string> fields;  // empty: every field
  double rate_hz = 0.0;             // 0: every sample (the live view: 10)
  double theta_max_rad = 0.02;
  double timeout_s = -1.0;  // < 0: the default
};

/// The State fields --field may name (the keys of a State's JSON).
std::set<std::string> state_field_names() {
  const craned_State zero{};
  const craned::json::Json object = to_json_object(zero);  // items() must not outlive it
  std::set<std::string> names;
  for (const auto& item : object.items()) names.insert(item.key());
  return names;
}

/// {"type": TYPE, ...obj's keys (only `fields` when not empty)...}
craned::json::Json typed(const char* type, const craned::json::Json& obj,
                         const std::set<std::string>& fields) {
  craned::json::Json out;
  out["type"] = type;
  for (const auto& item : obj.items()) {
    if (fields.empty() || fields.count(item.key()) > 0) out[item.key()] = item.value();
  }
  return out;
}

/// "name=value name=value" of the selected fields (line output with --field).
std::string field_line(const craned::json::Json& obj, const std::set<std::string>& fields) {
  std::string line;
  for (const auto& item : obj.items()) {
    if (fields.count(item.key()) == 0) continue;
    if (!line.empty()) line += ' ';
    line += item.key() + "=" +
            (item.value().is_string() ? item.value().get<std::string>()
                                      : craned::json::dump_compact(item.value()));
  }
  return line;
}

std::string clock_text() {
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char buf[16];
  std::strftime(buf, sizeof buf, "%H:%M:%S", &local);
  return buf;
}

/// The full-screen view (ncurses): set up in the constructor, restored in
/// the destructor (also on an exception).
class Screen {
 public:
  Screen() {
    initscr();
    cbreak();
    noecho();
    nodelay(stdscr, TRUE);
    keypad(stdscr, TRUE);
    curs_set(0);
    if (has_colors()) {
      start_color();
      use_default_colors();
      init_pair(1, COLOR_YELLOW, -1);
      init_pair(2, COLOR_RED, -1);
    }
  }
  ~Screen() { endwin(); }
  Screen(const Screen&) = delete;
  Screen& operator=(const Screen&) = delete;

  /// false when the operator pressed q.
  bool poll_keys() {
    for (int ch = getch(); ch != ERR; ch = getch()) {
      if (ch == 'q' || ch == 'Q') return false;
    }
    return true;
  }
  void draw(const craned::monitor::ViewModel& m) {
    int h = 0, w = 0;
    getmaxyx(stdscr, h, w);
    erase();
    const auto lines = craned::monitor::render(m, w, h);
    for (int y = 0; y < static_cast<int>(lines.size()) && y < h; ++y) {
      using Style = craned::monitor::ViewLine::Style;
      attr_t a = A_NORMAL;
      switch (lines[static_cast<std::size_t>(y)].style) {
        case Style::kTitle:
          a = A_BOLD;
          break;
        case Style::kWarning:
          a = has_colors() ? COLOR_PAIR(1) : A_BOLD;
          break;
        case Style::kAlarm:
          a = A_BOLD | (has_colors() ? COLOR_PAIR(2) : A_REVERSE);
          break;
        case Style::kNormal:
          break;
      }
      attron(a);
      mvaddnstr(y, 0, lines[static_cast<std::size_t>(y)].text.c_str(), w);
      attroff(a);
    }
    refresh();
  }
};

int run(const Options& o) {
  std::string config;
  try {
    config = resolve_tool_config(o.dds_config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-monitor: %s\n", e.what());
    return 2;
  }
  std::optional<SecurityFiles> security;
  if (!o.security_dir.empty()) {
    try {
      security = security_files_in(o.security_dir, "--security");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "crane-monitor: %s\n", e.what());
      return 2;
    }
  }
  const std::set<std::string> fields(o.fields.begin(), o.fields.end());
  const double timeout_s = o.timeout_s >= 0.0 ? o.timeout_s : (o.once ? 10.0 : 0.0);
  const bool tui = !o.json && !o.once && !o.lines && fields.empty() && isatty(STDOUT_FILENO) == 1 &&
                   isatty(STDIN_FILENO) == 1;
  const double rate_hz = o.rate_hz > 0.0 ? o.rate_hz : (tui ? 10.0 : 0.0);
  const auto min_gap_ns =
      rate_hz > 0.0 ? static_cast<std::uint64_t>(1e9 / rate_hz) : std::uint64_t{0};

  const std::string partition = o.crane_id.empty() ? "craned/*" : crane_partition(o.crane_id);
  Participant p(o.domain, config, security ? &*security : nullptr);
  const dds_entity_t state_topic = p.create_topic(&craned_State_desc, kStateTopic, set_state_qos);
  const dds_entity_t event_topic = p.create_topic(&craned_Event_desc, kEventTopic, set_event_qos);
  const dds_entity_t states = p.create_reader(state_topic, set_state_qos, kStateTopic, partition);
  // --once is about the first state sample only: no events then.
  const dds_entity_t events =
      o.once ? 0 : p.create_reader(event_topic, set_event_qos, kEventTopic, partition);

  const dds_entity_t ws = check(dds_create_waitset(p.get()), "dds_create_waitset");
  const dds_entity_t state_cond =
      check(dds_create_readcondition(states, DDS_ANY_STATE), "dds_create_readcondition(state)");
  check(dds_waitset_attach(ws, state_cond, 0), "dds_waitset_attach(state)");
  if (events != 0) {
    const dds_entity_t event_cond =
        check(dds_create_readcondition(events, DDS_ANY_STATE), "dds_create_readcondition(event)");
    check(dds_waitset_attach(ws, event_cond, 0), "dds_waitset_attach(event)");
  }

  const auto wanted = [&](std::string_view id) { return o.crane_id.empty() || id == o.crane_id; };
  std::uint64_t last_sample_ns = monotonic_ns();
  std::uint64_t last_printed_ns = 0;
  bool printed_any = false;

  craned::monitor::ViewModel model;
  model.theta_max_rad = o.theta_max_rad;
  model.crane_filter = o.crane_id;
  model.domain = o.domain;
  std::optional<Screen> screen;
  if (tui) screen.emplace();
  bool dirty = true;

  constexpr std::uint32_t kBatch = 16;
  craned_State state_samples[kBatch];
  craned_Event event_samples[kBatch];
  void* state_ptrs[kBatch];
  void* event_ptrs[kBatch];
  dds_sample_info_t infos[kBatch];
  for (std::uint32_t i = 0; i < kBatch; ++i) {
    state_ptrs[i] = &state_samples[i];
    event_ptrs[i] = &event_samples[i];
  }

  while (g_interrupted == 0) {
    const dds_return_t woken = dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(tui ? 100 : 200));
    if (woken < 0) throw DdsError("dds_waitset_wait", woken);
    if (screen && !screen->poll_keys()) break;

    const dds_return_t ne =
        events == 0 ? 0
                    : check(dds_take(events, event_ptrs, infos, kBatch, kBatch), "dds_take(event)");
    for (dds_return_t i = 0; i < ne; ++i) {
      const craned_Event& e = event_samples[i];
      if (!infos[i].valid_data || !wanted(text_view(e.crane_id))) continue;
      if (tui) {
        model.add_event(e, clock_text());
        dirty = true;
      } else if (o.json) {
        std::printf("%s\n",
                    craned::json::dump_compact(typed("event", to_json_object(e), {})).c_str());
      } else {
        std::printf("%s\n", event_line(e).c_str());
      }
    }

    const dds_return_t ns =
        check(dds_take(states, state_ptrs, infos, kBatch, kBatch), "dds_take(state)");
    for (dds_return_t i = 0; i < ns; ++i) {
      const craned_State& s = state_samples[i];
      if (!infos[i].valid_data || !wanted(text_view(s.crane_id))) continue;
      const std::uint64_t now = monotonic_ns();
      last_sample_ns = now;
      if (tui) {
        model.state = s;
        dirty = true;
        continue;
      }
      if (printed_any && min_gap_ns > 0 && now - last_printed_ns < min_gap_ns) continue;
      printed_any = true;
      last_printed_ns = now;
      if (o.json) {
        std::printf("%s\n",
                    craned::json::dump_compact(typed("state", to_json_object(s), fields)).c_str());
      } else if (!fields.empty()) {
        std::printf("%s\n", field_line(to_json_object(s), fields).c_str());
      } else {
        std::printf("%s\n", state_line(s).c_str());
      }
      if (o.once) {
        std::fflush(stdout);
        return 0;
      }
    }
    if (tui) {
      const std::uint64_t now = monotonic_ns();
      model.state_age_s = static_cast<double>(now - last_sample_ns) * 1e-9;
      // Redraw on news (at most rate_hz) and at least twice a second (the age).
      if ((dirty && now - last_printed_ns >= min_gap_ns) || now - last_printed_ns > 500'000'000) {
        screen->draw(model);
        last_printed_ns = now;
        dirty = false;
      }
    } else {
      std::fflush(stdout);
    }

    if (timeout_s > 0.0 &&
        static_cast<double>(monotonic_ns() - last_sample_ns) * 1e-9 > timeout_s) {
      screen.reset();
      std::fprintf(stderr, "crane-monitor: no craned/state sample%s%s on DDS domain %u for %g s\n",
                   o.crane_id.empty() ? "" : " from crane ", o.crane_id.c_str(), o.domain,
                   timeout_s);
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"crane-monitor: live view of craned/state and craned/event"};
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 230));
  app.add_option("--crane-id", o.crane_id, "show only this crane (default: every crane)");
  app.add_option(
      "--dds-config", o.dds_config,
      "Cyclone DDS configuration file (default: $CYCLONEDDS_URI, else config/cyclonedds.xml)");
  app.add_option("--security", o.security_dir,
                 "DDS Security identity folder (tools/craned-pki monitor DIR NAME: DIR/NAME)");
  app.add_flag("--json", o.json,
               "one JSON object per line per sample, with \"type\": \"state\" or \"event\"");
  app.add_option("--field", o.fields,
                 "state samples carry only these State fields (repeatable, or a,b,c); "
                 "--json and line output")
      ->delimiter(',');
  app.add_option("--rate", o.rate_hz,
                 "at most HZ state samples per second (events always; the live view: 10)")
      ->check(CLI::Range(0.1, 1000.0));
  app.add_flag("--lines", o.lines, "one text line per sample, also on a terminal");
  app.add_option("--theta-max", o.theta_max_rad,
                 "the swing limit the live view draws the swing against, rad (crane.theta_max_rad)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--once", o.once, "exit 0 after the first state sample");
  app.add_option(
         "--timeout", o.timeout_s,
         "exit 1 when no state sample arrives for S seconds (default 10 with --once, else none)")
      ->check(CLI::NonNegativeNumber);
  craned::tools::add_standard_flags(
      app, "crane-monitor",
      {{0, "ok (--once: a state sample arrived; else stopped by SIGINT/SIGTERM)"},
       {1, "timeout: no state sample within --timeout"},
       {2, "bad arguments or DDS configuration"},
       {4, "DDS error"}});
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (!o.crane_id.empty()) {
    if (const std::string problem = id_problem(o.crane_id); !problem.empty()) {
      std::fprintf(stderr, "crane-monitor: --crane-id = \"%s\": %s\n", o.crane_id.c_str(),
                   problem.c_str());
      return 2;
    }
  }
  if (!o.fields.empty()) {
    const std::set<std::string> known = state_field_names();
    for (const std::string& f : o.fields) {
      if (known.count(f) == 0) {
        std::string list;
        for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
        std::fprintf(stderr, "crane-monitor: --field %s: not a State field (one of %s)\n",
                     f.c_str(), list.c_str());
        return 2;
      }
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-monitor: %s\n", e.what());
    return 4;
  }
}
