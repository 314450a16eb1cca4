// Validation of the commands that arrive on craned/command and craned/stop,
// before any of them reaches the real-time loop. Pure logic: the time is
// passed in, no DDS, no threads, so every rule is unit tested. Called by the
// DdsBridge command reader thread (not real-time). The sender is the NAME of
// the writer's partition craned/ID/NAME, checked by the bridge against the
// sample's sender field; with DDS Security it is the authenticated identity.
//
// Rules, checked in this order (the first that fails is the reason):
//   1. kind      GOTO, STOP, RESUME, ESTOP or RESET;
//   -- STOP and ESTOP stop here: they are always accepted, from any sender
//      (refusing a stop is the unsafe direction; a replayed stop only stops
//      the crane; an invalid sender is recorded as "?"). They take no room in
//      the sender table; a known sender's number is used up when it passes 4.
//   2. sender    a valid id (1..31 of [A-Za-z0-9._@:-]), and on
//                `allowed_senders` when that list is set;
//   3. table     the sender is known, or the table (max_senders) has room.
//                Senders are NEVER forgotten while craned runs: forgetting
//                one would let its old commands be replayed. A full table
//                refuses new senders (STOP/ESTOP still pass);
//   4. sequence  newer than the sender's last (serial-number arithmetic, RFC
//                1982, so it may wrap) and at most sequence_window +
//                (milliseconds since that last one) ahead of it: a sender
//                whose sequence is its clock in ms (crane-cmd) always fits; a
//                forged far-future number is rejected and NOT remembered, so it
//                cannot lock the sender out. Every command that passes 4 uses
//                up its number, even if a later rule rejects it (no replay);
//   5. target_m  (GOTO only) finite and inside [x_min_m, x_max_m];
//   6. rate      at most `max_per_second` accepted commands in any 1 s
//                window per sender (STOP and ESTOP never count against it).
// Reasons name the field and value; sender text in them is sanitized().
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "craned/dds/records.hpp"

namespace craned::dds {

/// What the validator enforces. Travel limits come from the crane's
/// configuration; the rest from the `dds.commands` section (see
/// read_command_policy in settings.hpp).
struct CommandPolicy {
  double x_min_m = 0.0;                      ///< lowest GOTO target, m
  double x_max_m = 0.0;                      ///< highest GOTO target, m
  std::uint32_t max_per_second = 5;          ///< per sender, STOP/ESTOP exempt
  std::vector<std::string> allowed_senders;  ///< empty: any sender
  std::size_t max_senders = 64;              ///< senders remembered (never forgotten)
  std::uint32_t sequence_window = 60'000;    ///< numbers ahead allowed beyond the elapsed ms
};

/// A command as it arrived (fields of craned::Command).
struct CommandInput {
  std::string_view sender;
  std::uint32_t sequence = 0;
  std::uint8_t kind = 0;
  double target_m = 0.0;
};

/// The answer for one command.
struct Verdict {
  bool accepted = false;
  /// Accepted: what was accepted ("GOTO target_m = 3.5 m"). Rejected: the
  /// field and its value ("target_m = 12.5: outside the travel limits [0, 10] m").
  std::string reason;
  /// The command for the loop (meaningful when accepted).
  CommandRecord record;
};

class CommandValidator {
 public:
  /// Throws std::invalid_argument naming the field when the policy is
  /// inconsistent (x_min_m >= x_max_m, non-finite limits, max_per_second 0).
  explicit CommandValidator(CommandPolicy policy);

  /// Checks `command` received at `now_ns` (CLOCK_MONOTONIC, ns) and
  /// updates the per-sender state (sequence, rate window). The record of an
  /// accepted command carries `authenticated`.
  Verdict check(const CommandInput& command, std::uint64_t now_ns, bool authenticated = false);

  const CommandPolicy& policy() const { return policy_; }
  /// Senders currently remembered (for tests and diagnostics).
  std::size_t senders_tracked() const { return senders_.size(); }

 private:
  struct SenderState {
    std::uint32_t last_sequence = 0;
    std::uint64_t last_sequence_ns = 0;      // when last_sequence was used up
    std::vector<std::uint64_t> accepted_ns;  // ring of the last max_per_second accept times
    std::size_t next = 0;                    // next slot of the ring
  };

  bool allowed(std::string_view sender) const;
  /// The sender's state, created when there is room; nullptr when the table is full.
  SenderState* find_or_add(std::string_view sender, std::uint32_t sequence, std::uint64_t now_ns,
                           bool& is_new);
  /// "" when `sequence` may follow the sender's last one, else the reason.
  std::string sequence_problem(const SenderState& s, std::string_view sender,
                               std::uint32_t sequence, std::uint64_t now_ns) const;

  CommandPolicy policy_;
  std::unordered_map<std::string, SenderState> senders_;
};

}  // namespace craned::dds
