// Rerunning a recording through the current build's control loop
// (crane-replay; docs/replay.md, "Replaying"): the recorded configuration
// (its attachments) or another one, the replay drivers (type: replay) on the
// recording, the loop stepped at every recorded cycle's time with the
// recorded DDS commands, stop-margin updates and shutdown request fed in at
// the cycles that took them, as fast as the CPU allows (no clock, no
// sleeping); each cycle's record compared with the recorded one.
//
// Compared: every field of the cycle record except the wall-clock timing
// (latency_us, exec_us, solve_us, command_us) and the simulated world's
// truth (has_truth, world_t_s, true_*: the world is not replayed), bit for
// bit (the JSON texts of the numbers, which round-trip). The drive calls
// the loop made are compared with the recorded ones too.
//
// Threads: one (start-up code; not real time).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "craned/record/json_writer.hpp"

namespace craned::recording {

/// Bad input to the replay: a file that is not a complete recording, a
/// recording without its configuration or cycles, a configuration that does
/// not fit it. crane-replay exits 2.
class ReplayInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ModeChange {
  std::uint64_t cycle = 0;
  double t_s = 0.0;
  std::string mode;
};

struct FieldDifference {
  std::string field;
  std::string recorded;  ///< its JSON text
  std::string replayed;
};

struct ReplayResult {
  std::string file;
  std::string config;  ///< "recorded" or the --config path
  std::uint64_t cycles_recorded = 0;
  std::uint64_t cycles_replayed = 0;
  std::uint64_t cycles_differing = 0;
  bool identical = false;
  std::optional<std::uint64_t> first_divergent_cycle;  ///< the record's `cycle`
  std::optional<double> first_divergent_t_s;
  std::vector<FieldDifference> first_differences;  ///< at that cycle
  std::vector<ModeChange> modes_recorded, modes_replayed;
  std::optional<double> brake_decision_t_s_recorded, brake_decision_t_s_replayed;
  double max_force_difference_n = 0.0;
  std::optional<std::uint64_t> max_force_difference_cycle;
  bool drive_commands_identical = false;
  std::uint64_t drive_commands_recorded = 0, drive_commands_replayed = 0;
  double wall_s = 0.0;  ///< the rerun's wall time (not compared)
  // For the plot: per compared cycle.
  std::vector<double> t_s, x_recorded, x_replayed, v_recorded, v_replayed, theta_recorded,
      theta_replayed, force_recorded, force_replayed;
};

/// Reruns `file` (with `config_file`, or the recorded configuration when
/// empty). Throws ReplayInputError for bad input (naming the file and why).
ReplayResult replay(const std::string& file, const std::string& config_file = {});

/// The JSON object of crane-replay --json (keys: docs/replay.md).
std::string replay_json(const ReplayResult& r);
/// The fields of the cycle record the comparison leaves out.
bool replay_ignores_field(const std::string& name);

}  // namespace craned::recording
