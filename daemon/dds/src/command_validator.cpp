#include "craned/dds/command_validator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace craned::dds {
namespace {

constexpr std::uint64_t kRateWindowNs = 1'000'000'000ULL;

// "%g" with enough digits to tell values apart.
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string quoted(std::string_view s) {
  return "\"" + std::string(s) + "\"";
}

// RFC 1982: `a` is newer than `b` when it is ahead by less than half the range.
bool newer(std::uint32_t a, std::uint32_t b) {
  return static_cast<std::int32_t>(a - b) > 0;
}

bool known_kind(std::uint8_t kind) {
  return kind <= static_cast<std::uint8_t>(CommandKind::kReset);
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

CommandValidator::SenderState& CommandValidator::remember(std::string_view sender,
                                                          std::uint64_t now_ns, bool& is_new) {
  auto it = senders_.find(std::string(sender));
  is_new = it == senders_.end();
  if (is_new) {
    if (senders_.size() >= policy_.max_senders) {
      // Bounded memory: forget the sender heard from least recently.
      auto oldest = std::min_element(senders_.begin(), senders_.end(), [](auto& a, auto& b) {
        return a.second.last_seen_ns < b.second.last_seen_ns;
      });
      senders_.erase(oldest);
    }
    it = senders_.emplace(std::string(sender), SenderState{}).first;
    it->second.accepted_ns.assign(policy_.max_per_second, 0);
  }
  it->second.last_seen_ns = now_ns;
  return it->second;
}

Verdict CommandValidator::check(const CommandInput& c, std::uint64_t now_ns) {
  // 1. sender
  if (c.sender.empty()) return reject("sender = \"\": must not be empty");
  if (!allowed(c.sender)) {
    return reject("sender = " + quoted(c.sender) + ": not in dds.commands.allowed_senders");
  }

  // 2. sequence (uses up the number whatever the outcome below)
  bool is_new = false;
  SenderState& s = remember(c.sender, now_ns, is_new);
  if (!is_new && !newer(c.sequence, s.last_sequence)) {
    return reject("sequence = " + std::to_string(c.sequence) + " from " + quoted(c.sender) +
                  ": not newer than " + std::to_string(s.last_sequence) +
                  " (repeated or out of order)");
  }
  s.last_sequence = c.sequence;

  // 3. kind
  if (!known_kind(c.kind)) {
    return reject("kind = " + std::to_string(c.kind) +
                  ": unknown (GOTO 0, STOP 1, RESUME 2, ESTOP 3, RESET 4)");
  }
  const auto kind = static_cast<CommandKind>(c.kind);

  // 4. target
  if (kind == CommandKind::kGoto) {
    if (!std::isfinite(c.target_m)) {
      return reject("target_m = " + number(c.target_m) + ": not a finite number");
    }
    if (c.target_m < policy_.x_min_m || c.target_m > policy_.x_max_m) {
      return reject("target_m = " + number(c.target_m) + ": outside the travel limits [" +
                    number(policy_.x_min_m) + ", " + number(policy_.x_max_m) + "] m");
    }
  }

  // 5. rate (the ring holds the last max_per_second accept times; its
  // oldest entry is the one about to be overwritten)
  const bool rate_limited = kind != CommandKind::kStop && kind != CommandKind::kEstop;
  if (rate_limited) {
    const std::uint64_t oldest = s.accepted_ns[s.next];
    if (oldest != 0 && now_ns - oldest < kRateWindowNs) {
      return reject(std::string(to_string(kind)) + " from " + quoted(c.sender) +
                    ": more than max_per_second = " + std::to_string(policy_.max_per_second) +
                    " commands in 1 s");
    }
  }
  // Every accepted command counts towards the window (stops too).
  s.accepted_ns[s.next] = now_ns == 0 ? 1 : now_ns;  // 0 marks an empty slot
  s.next = (s.next + 1) % s.accepted_ns.size();

  Verdict v;
  v.accepted = true;
  v.reason = kind == CommandKind::kGoto ? "GOTO target_m = " + number(c.target_m) + " m"
                                        : std::string(to_string(kind));
  v.record.received_ns = now_ns;
  v.record.sequence = c.sequence;
  v.record.kind = kind;
  v.record.target_m = kind == CommandKind::kGoto ? c.target_m : 0.0;
  set_text(v.record.sender, c.sender);
  return v;
}

}  // namespace craned::dds
