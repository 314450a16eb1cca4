// dds-rogue: a participant that tries what the attacker did, for the
// security tests: for --seconds S it publishes craned/state of --crane-id at
// x = 200 m and writes ESTOP, RESET and GOTO commands as --sender, with or
// without a DDS Security identity (--security DIR, may be another CA's).
// Prints what it could create; exit 0 when it ran (whether or not anyone
// listened), 4 when DDS (or DDS Security) refused an entity (message on stderr).
#include <chrono>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <thread>

#include "craned.h"
#include "craned/dds/participant.hpp"
#include "craned/dds/records.hpp"

using namespace craned::dds;

int main(int argc, char** argv) {
  std::uint32_t domain = 0;
  std::string crane = "crane-1", sender = "rogue", security_dir, only;
  double seconds = 3.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--domain") domain = static_cast<std::uint32_t>(std::stoul(v));
    if (k == "--crane-id") crane = v;
    if (k == "--sender") sender = v;
    if (k == "--security") security_dir = v;
    if (k == "--seconds") seconds = std::stod(v);
    if (k == "--only") only = v;  // "state" or "commands"
  }
  try {
    std::optional<SecurityFiles> sec;
    if (!security_dir.empty()) sec = security_files_in(security_dir, "--security");
    Participant p(domain, loopback_config_xml(), sec ? &*sec : nullptr);
    dds_entity_t state = 0, command = 0, stop = 0;
    if (only != "commands") {
      const dds_entity_t t = p.create_topic(&craned_State_desc, kStateTopic, set_state_qos);
      state = p.create_writer(t, set_state_qos, kStateTopic, crane_partition(crane));
      std::printf("state writer created\n");
    }
    if (only != "state") {
      const dds_entity_t tc = p.create_topic(&craned_Command_desc, kCommandTopic, set_command_qos);
      const dds_entity_t ts = p.create_topic(&craned_Command_desc, kStopTopic, set_stop_qos);
      command =
          p.create_writer(tc, set_command_qos, kCommandTopic, sender_partition(crane, sender));
      stop = p.create_writer(ts, set_stop_qos, kStopTopic, sender_partition(crane, sender));
      std::printf("command writers created\n");
    }
    std::fflush(stdout);
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    std::uint32_t seq = 1;
    while (std::chrono::steady_clock::now() < until) {
      if (state != 0) {
        craned_State s{};
        set_text(s.crane_id, crane);
        s.mode = craned_MODE_IDLE;
        s.x_m = 200.0;
        s.cycle = seq;
        (void)dds_write(state, &s);
      }
      if (command != 0) {
        for (const std::uint8_t kind :
             {craned_COMMAND_ESTOP, craned_COMMAND_RESET, craned_COMMAND_GOTO}) {
          craned_Command c{};
          set_text(c.crane_id, crane);
          set_text(c.sender, sender);
          c.sequence = seq++;
          c.kind = kind;
          c.target_m = 1.0;
          (void)dds_write(kind == craned_COMMAND_ESTOP ? stop : command, &c);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds-rogue: %s\n", e.what());
    return 4;
  }
}
