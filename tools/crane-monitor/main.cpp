// crane-monitor: a live view of craned/state and craned/event.
//
//   crane-monitor [--domain N] [--crane-id ID] [--dds-config FILE] [--security DIR]
//                 [--json] [--once] [--timeout S]
//
// Reads the partition craned/ID (--crane-id) or every craned/* partition.
// --security DIR: an identity folder of tools/craned-pki (monitor or
// operator): only then does it see a craned that runs with DDS Security, and
// then only craned participants the CAs vouch for.
//
// Text (default): on a terminal one refreshing state line, with the events
// printed above it as they arrive (the last 50 first: the event topic is
// transient local); otherwise one line per sample.
// --json: one JSON object per line per sample: a state sample's keys are the
// State fields; an event is {"event": {...Event fields...}}.
// --once: print the first state sample (no events) and exit 0.
// --timeout S: exit 1 when no state sample arrives for S seconds (default 10
// with --once, else 0 = wait for ever).
// Exit codes: 0 ok, 1 timeout, 2 bad arguments or DDS configuration, 4 DDS error.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>

#include "craned.h"
#include "craned/dds/json.hpp"
#include "craned/dds/participant.hpp"
#include "craned/dds/records.hpp"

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
  double timeout_s = -1.0;  // < 0: the default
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
  const double timeout_s = o.timeout_s >= 0.0 ? o.timeout_s : (o.once ? 10.0 : 0.0);
  const bool tty = !o.json && isatty(STDOUT_FILENO) == 1;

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
  std::string last_state;  // the refreshing line on a terminal
  std::uint64_t last_sample_ns = monotonic_ns();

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
    const dds_return_t woken = dds_waitset_wait(ws, nullptr, 0, DDS_MSECS(200));
    if (woken < 0) throw DdsError("dds_waitset_wait", woken);

    const dds_return_t ne =
        events == 0 ? 0
                    : check(dds_take(events, event_ptrs, infos, kBatch, kBatch), "dds_take(event)");
    for (dds_return_t i = 0; i < ne; ++i) {
      const craned_Event& e = event_samples[i];
      if (!infos[i].valid_data || !wanted(text_view(e.crane_id))) continue;
      if (o.json) {
        const craned::json::Json line = {{"event", to_json_object(e)}};
        std::printf("%s\n", craned::json::dump_compact(line).c_str());
      } else if (tty) {
        std::printf("\r\033[K%s\n%s", event_line(e).c_str(), last_state.c_str());
      } else {
        std::printf("%s\n", event_line(e).c_str());
      }
    }

    const dds_return_t ns =
        check(dds_take(states, state_ptrs, infos, kBatch, kBatch), "dds_take(state)");
    for (dds_return_t i = 0; i < ns; ++i) {
      const craned_State& s = state_samples[i];
      if (!infos[i].valid_data || !wanted(text_view(s.crane_id))) continue;
      last_sample_ns = monotonic_ns();
      if (o.json) {
        std::printf("%s\n", to_json(s).c_str());
      } else if (tty) {
        last_state = state_line(s);
        std::printf("\r\033[K%s", last_state.c_str());
      } else {
        std::printf("%s\n", state_line(s).c_str());
      }
      if (o.once) {
        if (tty) std::printf("\n");
        std::fflush(stdout);
        return 0;
      }
    }
    std::fflush(stdout);

    if (timeout_s > 0.0 &&
        static_cast<double>(monotonic_ns() - last_sample_ns) * 1e-9 > timeout_s) {
      if (tty) std::printf("\n");
      std::fprintf(stderr, "crane-monitor: no craned/state sample%s%s on DDS domain %u for %g s\n",
                   o.crane_id.empty() ? "" : " from crane ", o.crane_id.c_str(), o.domain,
                   timeout_s);
      return 1;
    }
  }
  if (tty) std::printf("\n");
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
  app.add_flag("--json", o.json, "one JSON object per line per sample");
  app.add_flag("--once", o.once, "exit 0 after the first state sample");
  app.add_option(
         "--timeout", o.timeout_s,
         "exit 1 when no state sample arrives for S seconds (default 10 with --once, else none)")
      ->check(CLI::NonNegativeNumber);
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
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-monitor: %s\n", e.what());
    return 4;
  }
}
