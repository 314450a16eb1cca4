// Validation of the commands that arrive on craned/command, before any of
// them reaches the real-time loop. Pure logic: the time is passed in, no DDS,
// no threads, so every rule is unit tested. Called by the DdsBridge command
// reader thread (not real-time).
//
// Rules, checked in this order (the first that fails is the reason):
//   1. sender    not empty, and on `allowed_senders` when that list is set
//                (masquerade, insertion);
//   2. sequence  newer than the last one seen from the same sender, in
//                serial-number arithmetic (RFC 1982) so that it may wrap
//                (repetition, wrong sequence). Every command that passes
//                rule 1 uses up its sequence number, even if a later rule
//                rejects it, so a rejected command cannot be replayed either;
//   3. kind      GOTO, STOP, RESUME, ESTOP or RESET;
//   4. target_m  (GOTO only) finite and inside [x_min_m, x_max_m];
//   5. rate      at most `max_per_second` accepted commands in any 1 s
//                window per sender. STOP and ESTOP are never rate limited:
//                refusing a stop would be the unsafe direction.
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
  std::size_t max_senders = 64;  ///< senders remembered; the least recently seen is forgotten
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
  /// updates the per-sender state (sequence, rate window).
  Verdict check(const CommandInput& command, std::uint64_t now_ns);

  const CommandPolicy& policy() const { return policy_; }
  /// Senders currently remembered (for tests and diagnostics).
  std::size_t senders_tracked() const { return senders_.size(); }

 private:
  struct SenderState {
    std::uint32_t last_sequence = 0;
    std::uint64_t last_seen_ns = 0;
    std::vector<std::uint64_t> accepted_ns;  // ring of the last max_per_second accept times
    std::size_t next = 0;                    // next slot of the ring
  };

  bool allowed(std::string_view sender) const;
  SenderState& remember(std::string_view sender, std::uint64_t now_ns, bool& is_new);

  CommandPolicy policy_;
  std::unordered_map<std::string, SenderState> senders_;
};

}  // namespace craned::dds
