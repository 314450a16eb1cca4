#include "craned/dds/command_validator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "craned/dds/participant.hpp"

namespace craned::dds {
namespace {

constexpr std::uint64_t kRateWindowNs = 1'000'000'000ULL;

// "%g" with enough digits to tell values apart.
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

// Sender text in a reason: sanitized, so that no newline or ESC reaches a log.
std::string quoted(std::string_view s) {
  return "\"" + sanitized(s, kIdMaxLength + 1) + "\"";
}

// RFC 1982: `a` is newer than `b` when it is ahead by less than half the range.
bool newer(std::uint32_t a, std::uint32_t b) {
  return static_cast<std::int32_t>(a - b) > 0;
}

bool known_kind(std::uint8_t kind) {
  return kind <= static_cast<std::uint8_t>(CommandKind::kHome);
}

Verdict reject(std::string reason) {
  Verdict v;
  v.accepted = false;
  v.reason = std::move(reason);
  return v;
}

}  // namespace

CommandValidator::CommandValidator(CommandPolicy policy) : policy_(std::move(policy)) {
  if (!std::isfinite(policy_.x_min_m) || !std::isfinite(policy_.x_max_m)) {
    throw std::invalid_argument("x_min_m = " + number(policy_.x_min_m) + ", x_max_m = " +
                                number(policy_.x_max_m) + ": travel limits must be finite");
  }
  if (!(policy_.x_min_m < policy_.x_max_m)) {
    throw std::invalid_argument("x_min_m = " + number(policy_.x_min_m) + ", x_max_m = " +
                                number(policy_.x_max_m) + ": x_min_m must be < x_max_m");
  }
  if (policy_.max_per_second == 0) {
    throw std::invalid_argument("max_per_second = 0: must be >= 1");
  }
  if (policy_.max_senders == 0) {
    throw std::invalid_argument("max_senders = 0: must be >= 1");
  }
}

bool CommandValidator::allowed(std::string_view sender) const {
  if (policy_.allowed_senders.empty()) return true;
  return std::find(policy_.allowed_senders.begin(), policy_.allowed_senders.end(), sender) !=
         policy_.allowed_senders.end();
}

CommandValidator::SenderState* CommandValidator::find_or_add(std::string_view sender,
                                                             std::uint32_t sequence,
                                                             std::uint64_t now_ns, bool& is_new) {
  auto it = senders_.find(std::string(sender));
  is_new = it == senders_.end();
  if (!is_new) return &it->second;
  if (senders_.size() >= policy_.max_senders) return nullptr;  // never forget one instead
  SenderState st;
  st.last_sequence = sequence;
  st.last_sequence_ns = now_ns;
  st.accepted_ns.assign(policy_.max_per_second, 0);
  return &senders_.emplace(std::string(sender), std::move(st)).first->second;
}

std::string CommandValidator::sequence_problem(const SenderState& s, std::string_view sender,
                                               std::uint32_t sequence, std::uint64_t now_ns) const {
  if (!newer(sequence, s.last_sequence)) {
    return "sequence = " + std::to_string(sequence) + " from " + quoted(sender) +
           ": not newer than " + std::to_string(s.last_sequence) + " (repeated or out of order)";
  }
  const std::uint32_t ahead = sequence - s.last_sequence;
  const std::uint64_t elapsed_ms =
      now_ns > s.last_sequence_ns ? (now_ns - s.last_sequence_ns) / 1'000'000ULL : 0;
  const std::uint64_t allowed_ahead = policy_.sequence_window + elapsed_ms;
  if (ahead > allowed_ahead) {
    return "sequence = " + std::to_string(sequence) + " from " + quoted(sender) + ": " +
           std::to_string(ahead) + " ahead of " + std::to_string(s.last_sequence) +
           ", more than sequence_window " + std::to_string(policy_.sequence_window) + " + " +
           std::to_string(elapsed_ms) + " ms since it";
  }
  return "";
}

Verdict CommandValidator::check(const CommandInput& c, std::uint64_t now_ns, bool authenticated) {
  // 1. kind
  if (!known_kind(c.kind)) {
    return reject("kind = " + std::to_string(c.kind) +
                  ": unknown (GOTO 0, STOP 1, RESUME 2, ESTOP 3, RESET 4, "
                  "RESET_STOP_MARGINS 5, HOME 6)");
  }
  const auto kind = static_cast<CommandKind>(c.kind);
  const bool valid_sender = !c.sender.empty() && id_problem(std::string(c.sender)).empty();

  Verdict v;
  v.accepted = true;
  v.record.received_ns = now_ns;
  v.record.sequence = c.sequence;
  v.record.kind = kind;
  v.record.authenticated = authenticated;
  set_text(v.record.sender, valid_sender ? c.sender : std::string_view("?"));

  // STOP and ESTOP: always through, from anyone, and they take no room in
  // the table (a flood of stops under fresh names cannot fill it). A known
  // sender's number is used up when it fits.
  if (kind == CommandKind::kStop || kind == CommandKind::kEstop) {
    const auto it = valid_sender ? senders_.find(std::string(c.sender)) : senders_.end();
    if (it != senders_.end() &&
        sequence_problem(it->second, c.sender, c.sequence, now_ns).empty()) {
      it->second.last_sequence = c.sequence;
      it->second.last_sequence_ns = now_ns;
    }
    v.reason = to_string(kind);
    return v;
  }

  // 2. sender
  if (c.sender.empty()) return reject("sender = \"\": must not be empty");
  if (!valid_sender) {
    return reject("sender = " + quoted(c.sender) + ": " + id_problem(std::string(c.sender)));
  }
  if (!allowed(c.sender)) {
    return reject("sender = " + quoted(c.sender) + ": not in dds.commands.allowed_senders");
  }

  bool is_new = false;
  SenderState* s = find_or_add(c.sender, c.sequence, now_ns, is_new);

  // 3. table
  if (s == nullptr) {
    return reject("sender = " + quoted(c.sender) + ": sender table full (" +
                  std::to_string(policy_.max_senders) +
                  " senders since start, dds.commands.max_senders); STOP and ESTOP still pass");
  }

  // 4. sequence (a new sender's first number is its start; nothing to compare)
  if (!is_new) {
    if (std::string problem = sequence_problem(*s, c.sender, c.sequence, now_ns);
        !problem.empty()) {
      return reject(std::move(problem));
    }
    s->last_sequence = c.sequence;
    s->last_sequence_ns = now_ns;
  }

  // 5. target
  if (kind == CommandKind::kGoto) {
    if (!std::isfinite(c.target_m)) {
      return reject("target_m = " + number(c.target_m) + ": not a finite number");
    }
    if (c.target_m < policy_.x_min_m || c.target_m > policy_.x_max_m) {
      return reject("target_m = " + number(c.target_m) + ": outside the travel limits [" +
                    number(policy_.x_min_m) + ", " + number(policy_.x_max_m) + "] m");
    }
  }

  // 6. rate (the ring holds the last max_per_second accept times; its
  // oldest entry is the one about to be overwritten)
  const std::uint64_t oldest = s->accepted_ns[s->next];
  if (oldest != 0 && now_ns - oldest < kRateWindowNs) {
    return reject(std::string(to_string(kind)) + " from " + quoted(c.sender) +
                  ": more than max_per_second = " + std::to_string(policy_.max_per_second) +
                  " commands in 1 s");
  }
  s->accepted_ns[s->next] = now_ns == 0 ? 1 : now_ns;  // 0 marks an empty slot
  s->next = (s->next + 1) % s->accepted_ns.size();

  v.reason = kind == CommandKind::kGoto ? "GOTO target_m = " + number(c.target_m) + " m"
                                        : std::string(to_string(kind));
  v.record.target_m = kind == CommandKind::kGoto ? c.target_m : 0.0;
  return v;
}

}  // namespace craned::dds
