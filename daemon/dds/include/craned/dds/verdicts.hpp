// One verdict per command, given by the control loop: the commands it took in
// one cycle (from RtChannels::stops and ::commands), which of them the
// supervisor refused and why, and at the end of the cycle one
// kCommandApplied / kCommandRefused EventRecord per command (make_verdict).
//
//   cycle.clear();                          // at the start of the cycle
//   cycle.add(record);                      // every CommandRecord popped
//   cycle.refuse(CommandKind::kResume, "RESUME refused: corridor clear for 0.4 s of 2.0 s");
//   cycle.finish(stamp, mode_before, mode_after, state, push);  // one verdict each
//
// Of several GOTO (RESUME, RESET) taken in one cycle only the last acts: the
// earlier ones are refused as superseded by it. Several STOP / ESTOP all act
// (they are the same request). A command is applied when the supervisor did
// not refuse it.
//
// Threads: the real-time cycle. Fixed size, allocation-free, noexcept.
#pragma once

#include <charconv>
#include <cstddef>
#include <string_view>

#include "craned/dds/records.hpp"

namespace craned::dds {

class CycleCommands {
 public:
  /// Both queues' capacity: every command the loop can take in one cycle.
  static constexpr std::size_t kCapacity = CommandQueue::capacity() + StopQueue::capacity();

  void clear() noexcept { count_ = 0; }
  std::size_t size() const noexcept { return count_; }
  const CommandRecord& operator[](std::size_t i) const noexcept { return items_[i].record; }

  /// Remembers a command taken this cycle; false (and not remembered) when full.
  bool add(const CommandRecord& c) noexcept {
    if (count_ >= kCapacity) return false;
    items_[count_].record = c;
    items_[count_].refused = false;
    items_[count_].reason[0] = '\0';
    ++count_;
    return true;
  }

  /// The supervisor refused the command of `kind` that acts this cycle (the
  /// last one of that kind) with `reason`. False when none of that kind was taken.
  bool refuse(CommandKind kind, std::string_view reason) noexcept {
    for (std::size_t i = count_; i-- > 0;) {
      if (items_[i].record.kind != kind) continue;
      items_[i].refused = true;
      set_text(items_[i].reason, reason);
      return true;
    }
    return false;
  }

  /// Calls `push(const EventRecord&)` once per command, in the order taken.
  template <typename Push>
  void finish(std::uint64_t stamp_ns, Mode mode_from, Mode mode_to, const StateRecord& at,
              Push&& push) const noexcept {
    for (std::size_t i = 0; i < count_; ++i) {
      const Item& it = items_[i];
      const CommandRecord& c = it.record;
      Text reason;
      bool applied = !it.refused;
      const CommandRecord* later = superseded_by(i);
      if (later != nullptr) {
        applied = false;
        reason.add(name(c)).add(" refused: superseded by ").add(name(*later)).add(" #");
        reason.add_uint(later->sequence).add(" from ").add(text_view(later->sender));
      } else if (it.refused) {
        reason.add(text_view(it.reason));
      } else if (c.kind == CommandKind::kGoto) {
        reason.add("GOTO target_m = ").add_number(c.target_m).add(" m applied");
      } else {
        reason.add(name(c)).add(" applied");
      }
      push(make_verdict(c, applied, stamp_ns, mode_from, mode_to, at, reason.view()));
    }
  }

 private:
  // A reason built without allocating (std::to_chars, no printf).
  struct Text {
    char buf[kReasonMaxLength + 1] = {};
    std::size_t n = 0;
    Text& add(std::string_view t) noexcept {
      for (char ch : t) {
        if (n >= kReasonMaxLength) break;
        buf[n++] = ch;
      }
      return *this;
    }
    Text& add_uint(std::uint32_t v) noexcept {
      char tmp[16];
      const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
      return add(std::string_view(tmp, static_cast<std::size_t>(r.ptr - tmp)));
    }
    Text& add_number(double v) noexcept {  // as "%.9g"
      char tmp[32];
      const auto r = std::to_chars(tmp, tmp + sizeof tmp, v, std::chars_format::general, 9);
      return add(
          std::string_view(tmp, r.ec == std::errc() ? static_cast<std::size_t>(r.ptr - tmp) : 0));
    }
    std::string_view view() const noexcept { return std::string_view(buf, n); }
  };

  struct Item {
    CommandRecord record;
    bool refused = false;
    char reason[kReasonMaxLength + 1] = {};
  };

  static const char* name(const CommandRecord& c) noexcept { return to_string(c.kind); }

  // A later GOTO/RESUME/RESET of the same kind replaces this one.
  const CommandRecord* superseded_by(std::size_t i) const noexcept {
    const CommandKind k = items_[i].record.kind;
    if (k == CommandKind::kStop || k == CommandKind::kEstop) return nullptr;
    for (std::size_t j = count_; j-- > i + 1;) {
      if (items_[j].record.kind == k) return &items_[j].record;
    }
    return nullptr;
  }

  Item items_[kCapacity];
  std::size_t count_ = 0;
};

}  // namespace craned::dds
