// crane-cmd: send one command to craned and print its verdict.
//
//   crane-cmd [--domain N] [--crane-id ID] [--dds-config FILE] [--security DIR]
//             [--sender NAME] [--timeout S] goto X | stop | resume | estop | reset
//
// Publishes the command with a fresh sequence number (the wall-clock time in
// ms, so that it increases across invocations) in the partition
// craned/ID/SENDER: STOP and ESTOP on craned/stop, the others on
// craned/command. Then waits for the ONE verdict that carries this sequence
// and sender: COMMAND_APPLIED or COMMAND_REFUSED from the control loop, or
// COMMAND_REJECTED from craned's command reader. Prints it as one JSON line
// (stdout) and, when not applied, the exact reason (stderr).
// --security DIR: an identity folder of tools/craned-pki (DDS Security); the
// sender is then the certificate's CN unless --sender names it.
// Exit codes: 0 applied, 1 refused or rejected (the reason printed), 2 bad
// arguments (or DDS configuration), 3 timeout (no verdict), 4 DDS error
// (also: the permissions do not allow this command).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>

#include "craned.h"
#include "craned/dds/json.hpp"
#include "craned/dds/participant.hpp"
#include "craned/dds/records.hpp"
#include "craned/tools/cli.hpp"

namespace {

using namespace craned::dds;

constexpr int kApplied = 0;
constexpr int kNotApplied = 1;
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
  std::string sender;  // empty: default_sender(), or the certificate's CN
  std::string security_dir;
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
  std::optional<SecurityFiles> security;
  if (!o.security_dir.empty()) {
    try {
      security = security_files_in(o.security_dir, "--security");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "crane-cmd: %s\n", e.what());
      return kBadArguments;
    }
  }
  const auto deadline = monotonic_ns() + static_cast<std::uint64_t>(o.timeout_s * 1e9);

  const bool stop = o.kind == CommandKind::kStop || o.kind == CommandKind::kEstop;
  const char* topic_name = stop ? kStopTopic : kCommandTopic;
  Participant p(o.domain, config, security ? &*security : nullptr);
  const dds_entity_t event_topic = p.create_topic(&craned_Event_desc, kEventTopic, set_event_qos);
  const dds_entity_t command_topic =
      p.create_topic(&craned_Command_desc, topic_name, stop ? set_stop_qos : set_command_qos);
  // The reader first, so that it is being matched while we wait for the
  // daemon's command reader (the answer is transient local anyway).
  const dds_entity_t events =
      p.create_reader(event_topic, set_event_qos, kEventTopic, crane_partition(o.crane_id));
  const dds_entity_t writer = p.create_writer(command_topic, stop ? set_stop_qos : set_command_qos,
                                              topic_name, sender_partition(o.crane_id, o.sender));

  // A volatile sample written before discovery is lost: wait for a reader.
  for (;;) {
    dds_publication_matched_status_t st{};
    check(dds_get_publication_matched_status(writer, &st), "dds_get_publication_matched_status");
    if (st.current_count > 0) break;
    if (monotonic_ns() > deadline) {
      std::fprintf(stderr,
                   "crane-cmd: timeout: no reader of %s for crane \"%s\" on DDS domain %u "
                   "within %g s (is craned running%s?)\n",
                   topic_name, o.crane_id.c_str(), o.domain, o.timeout_s,
                   security ? ", with the same CAs" : ", without DDS Security");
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
      const bool verdict =
          infos[i].valid_data && text_view(e.crane_id) == o.crane_id &&
          (e.kind == craned_EVENT_COMMAND_APPLIED || e.kind == craned_EVENT_COMMAND_REFUSED ||
           e.kind == craned_EVENT_COMMAND_REJECTED) &&
          e.command_sequence == c.sequence && text_view(e.command_sender) == text_view(c.sender);
      if (!verdict) continue;
      std::printf("%s\n", to_json(e).c_str());
      std::fflush(stdout);
      if (e.kind == craned_EVENT_COMMAND_APPLIED) return kApplied;
      std::fprintf(stderr, "crane-cmd: %s #%u %s: %s\n", to_string(o.kind), c.sequence,
                   e.kind == craned_EVENT_COMMAND_REFUSED ? "refused by the control loop"
                                                          : "rejected by craned",
                   sanitized(text_view(e.reason), kReasonMaxLength + 1).c_str());
      return kNotApplied;
    }
  }
  std::fprintf(stderr,
               "crane-cmd: timeout: no verdict from crane \"%s\" on DDS domain %u within %g s "
               "(command #%u from %s; it may still have been applied)\n",
               o.crane_id.c_str(), o.domain, o.timeout_s, c.sequence, o.sender.c_str());
  return kTimeout;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"crane-cmd: send one command to craned and print its verdict as JSON"};
  craned::tools::add_standard_flags(
      app, "crane-cmd",
      {{0, "applied (COMMAND_APPLIED)"},
       {1, "refused or rejected (the reason on stderr)"},
       {2, "bad arguments or DDS configuration"},
       {3, "timeout: no verdict within --timeout"},
       {4, "DDS error (also: the DDS Security permissions do not allow this command)"}},
      "Waits for the verdict that carries this command's sequence: COMMAND_APPLIED or\n"
      "COMMAND_REFUSED (the control loop), COMMAND_REJECTED (craned's command reader).");
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 230));
  app.add_option("--crane-id", o.crane_id, "the crane that must execute the command")
      ->capture_default_str();
  app.add_option(
      "--dds-config", o.dds_config,
      "Cyclone DDS configuration file (default: $CYCLONEDDS_URI, else config/cyclonedds.xml)");
  app.add_option("--security", o.security_dir,
                 "DDS Security identity folder (tools/craned-pki operator DIR NAME ...: DIR/NAME)");
  app.add_option("--sender", o.sender,
                 "sender name (the partition craned/ID/NAME; default: the certificate's CN "
                 "with --security, else crane-cmd@HOST)");
  app.add_option("--timeout", o.timeout_s, "seconds to wait for the answer")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.require_subcommand(1);
  auto* go = app.add_subcommand("goto", "move to target X (m)");
  std::string target_text;
  go->add_option("X", target_text, "target position, m")->required();
  app.add_subcommand("stop", "anti-swing stop");
  app.add_subcommand("resume", "continue after HOLDING");
  app.add_subcommand("estop", "emergency stop (stop category 1: braking, then the drive off)");
  app.add_subcommand("reset", "acknowledge a FAULT or ESTOP, or arm after craned's start");
  app.add_subcommand("reset-stop-margins",
                     "the stop monitor's widened region margins back to the learned model "
                     "(at rest only; logged with the sender)");
  app.add_subcommand("home",
                     "run the trolley drive's homing procedure (homing.method: drive; IDLE, at "
                     "rest): GOTO is refused until the trolley is homed");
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
  } else if (action == "reset-stop-margins") {
    o.kind = CommandKind::kResetStopMargins;
  } else if (action == "home") {
    o.kind = CommandKind::kHome;
  } else {
    o.kind = CommandKind::kReset;
  }
  if (o.sender.empty()) {
    o.sender = o.security_dir.empty() ? default_sender()
                                      : certificate_common_name(o.security_dir + "/cert.pem");
    if (o.sender.empty()) {
      std::fprintf(stderr, "crane-cmd: --security = \"%s\": cannot read the CN of cert.pem\n",
                   o.security_dir.c_str());
      return kBadArguments;
    }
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
