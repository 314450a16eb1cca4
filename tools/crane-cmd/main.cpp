// crane-cmd: send one command to craned and print its answer.
//
//   crane-cmd [--domain N] [--crane-id ID] [--dds-config FILE] [--sender NAME]
//             [--timeout S] goto X | stop | resume | estop | reset
//
// Publishes a craned/command sample with a fresh sequence number (the
// wall-clock time in ms, so that it increases across invocations), waits for
// the COMMAND_ACCEPTED or COMMAND_REJECTED event that answers it and prints
// that event as one JSON line.
// Exit codes: 0 accepted, 1 rejected, 2 bad arguments (or DDS configuration),
// 3 timeout (no craned for this crane id answered), 4 DDS error.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>

#include "craned.h"
#include "craned/dds/json.hpp"
#include "craned/dds/participant.hpp"
#include "craned/dds/records.hpp"

namespace {

using namespace craned::dds;

constexpr int kAccepted = 0;
constexpr int kRejected = 1;
constexpr int kBadArguments = 2;
constexpr int kTimeout = 3;
constexpr int kDdsError = 4;

/// "crane-cmd@HOST", with every character an id may not contain replaced by
/// '-' (a host without a name reports "(none)"; the user's --sender, in
/// contrast, is checked and refused, never rewritten).
std::string default_sender() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') std::strcpy(host, "localhost");
  std::string s = std::string("crane-cmd@") + host;
  for (char& c : s) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' ||
                    c == '-' || c == '@' || c == ':';
    if (!ok) c = '-';
  }
  return s.substr(0, kIdMaxLength);
}

// Increasing across invocations; wraps after 49 days, which the daemon's
// serial-number comparison tolerates.
std::uint32_t fresh_sequence() {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::chrono::system_clock::now().time_since_epoch());
  return static_cast<std::uint32_t>(ms.count());
}

struct Options {
  std::uint32_t domain = 0;
  std::string crane_id = kDefaultCraneId;
  std::string dds_config;
  std::string sender = default_sender();
  double timeout_s = 5.0;
  CommandKind kind = CommandKind::kStop;
  double target_m = 0.0;
};

int run(const Options& o) {
  std::string config;
  try {
    config = resolve_tool_config(o.dds_config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-cmd: %s\n", e.what());
    return kBadArguments;
  }
  const auto deadline = monotonic_ns() + static_cast<std::uint64_t>(o.timeout_s * 1e9);

  Participant p(o.domain, config);
  const dds_entity_t event_topic = p.create_topic(&craned_Event_desc, kEventTopic, set_event_qos);
  const dds_entity_t command_topic =
      p.create_topic(&craned_Command_desc, kCommandTopic, set_command_qos);
  // The reader first, so that it is being matched while we wait for the
  // daemon's command reader (the answer is transient local anyway).
  const dds_entity_t events = p.create_reader(event_topic, set_event_qos, kEventTopic);
  const dds_entity_t writer = p.create_writer(command_topic, set_command_qos, kCommandTopic);

  // A volatile sample written before discovery is lost: wait for a reader.
  for (;;) {
    dds_publication_matched_status_t st{};
    check(dds_get_publication_matched_status(writer, &st), "dds_get_publication_matched_status");
    if (st.current_count > 0) break;
    if (monotonic_ns() > deadline) {
      std::fprintf(stderr,
                   "crane-cmd: timeout: no reader of %s on DDS domain %u within %g s "
                   "(is craned running?)\n",
                   kCommandTopic, o.domain, o.timeout_s);
      return kTimeout;
    }
    dds_sleepfor(DDS_MSECS(20));
  }

  craned_Command c{};
  set_text(c.crane_id, o.crane_id);
  c.sequence = fresh_sequence();
  c.kind = static_cast<std::uint8_t>(o.kind);
  c.target_m = o.kind == CommandKind::kGoto ? o.target_m : 0.0;
  set_text(c.sender, o.sender);
  check(dds_write(writer, &c), "dds_write(craned/command)");

  const dds_entity_t ws = check(dds_create_waitset(p.get()), "dds_create_waitset");
  const dds_entity_t cond =
      check(dds_create_readcondition(events, DDS_ANY_STATE), "dds_create_readcondition(event)");
  check(dds_waitset_attach(ws, cond, 0), "dds_waitset_attach(event)");

  constexpr std::uint32_t kBatch = 16;
  craned_Event samples[kBatch];
  void* ptrs[kBatch];
  dds_sample_info_t infos[kBatch];
  for (std::uint32_t i = 0; i < kBatch; ++i) ptrs[i] = &samples[i];

  while (monotonic_ns() < deadline) {
    const auto left = static_cast<dds_duration_t>(deadline - monotonic_ns());
    const dds_return_t woken = dds_waitset_wait(ws, nullptr, 0, left > 0 ? left : 0);
    if (woken < 0) throw DdsError("dds_waitset_wait", woken);
    const dds_return_t n = check(dds_take(events, ptrs, infos, kBatch, kBatch), "dds_take(event)");
    for (dds_return_t i = 0; i < n; ++i) {
      const craned_Event& e = samples[i];
      const bool answer =
          infos[i].valid_data && text_view(e.crane_id) == o.crane_id &&
          (e.kind == craned_EVENT_COMMAND_ACCEPTED || e.kind == craned_EVENT_COMMAND_REJECTED) &&
          e.command_sequence == c.sequence && text_view(e.command_sender) == text_view(c.sender);
      if (!answer) continue;
      std::printf("%s\n", to_json(e).c_str());
      std::fflush(stdout);
      return e.kind == craned_EVENT_COMMAND_ACCEPTED ? kAccepted : kRejected;
    }
  }
  std::fprintf(stderr,
               "crane-cmd: timeout: no answer from crane \"%s\" on DDS domain %u within %g s "
               "(command #%u from %s)\n",
               o.crane_id.c_str(), o.domain, o.timeout_s, c.sequence, o.sender.c_str());
  return kTimeout;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"crane-cmd: send one command to craned and print its answer as JSON"};
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 230));
  app.add_option("--crane-id", o.crane_id, "the crane that must execute the command")
      ->capture_default_str();
  app.add_option(
      "--dds-config", o.dds_config,
      "Cyclone DDS configuration file (default: $CYCLONEDDS_URI, else config/cyclonedds.xml)");
  app.add_option("--sender", o.sender, "sender name sent with the command")->capture_default_str();
  app.add_option("--timeout", o.timeout_s, "seconds to wait for the answer")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.require_subcommand(1);
  auto* go = app.add_subcommand("goto", "move to target X (m)");
  std::string target_text;
  go->add_option("X", target_text, "target position, m")->required();
  app.add_subcommand("stop", "anti-swing stop");
  app.add_subcommand("resume", "continue after HOLDING");
  app.add_subcommand("estop", "emergency stop");
  app.add_subcommand("reset", "acknowledge a FAULT or ESTOP");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : kBadArguments;
  }

  const std::string action = app.get_subcommands().front()->get_name();
  if (action == "goto") {
    o.kind = CommandKind::kGoto;
    std::size_t used = 0;
    try {
      o.target_m = std::stod(target_text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != target_text.size() || !std::isfinite(o.target_m)) {
      std::fprintf(stderr, "crane-cmd: goto: X = \"%s\": not a finite number of metres\n",
                   target_text.c_str());
      return kBadArguments;
    }
  } else if (action == "stop") {
    o.kind = CommandKind::kStop;
  } else if (action == "resume") {
    o.kind = CommandKind::kResume;
  } else if (action == "estop") {
    o.kind = CommandKind::kEstop;
  } else {
    o.kind = CommandKind::kReset;
  }
  for (const auto& [name, value] :
       {std::pair<const char*, const std::string&>{"--crane-id", o.crane_id},
        {"--sender", o.sender}}) {
    if (const std::string problem = id_problem(value); !problem.empty()) {
      std::fprintf(stderr, "crane-cmd: %s = \"%s\": %s\n", name, value.c_str(), problem.c_str());
      return kBadArguments;
    }
  }
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "crane-cmd: %s\n", e.what());
    return kDdsError;
  }
}
