// Hands the newest value from one producer thread to one consumer thread
// (a "triple buffer"): neither side blocks, allocates or waits, and the
// consumer always gets the most recent complete value. Older values that the
// consumer did not pick up in time are overwritten (the scan sequence shows
// the gap). Used for the I/O thread -> RT read() hand-off of RangeScans.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace craned::drivers::sick {

template <typename T>
class LatestBuffer {
 public:
  /// Producer: the slot to fill; it belongs to the producer until publish().
  T& write_slot() { return slots_[back_]; }
  /// Producer: makes the filled slot the newest value.
  void publish() {
    back_ = middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel) &
            kIndex;
  }

  /// Consumer: true when a newer value was published since the last call; it
  /// is then in read_slot().
  bool consume() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  /// Consumer: the value taken by the last successful consume().
  const T& read_slot() const { return slots_[front_]; }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;

  std::array<T, 3> slots_{};
  std::uint8_t back_ = 0;                // producer only
  std::atomic<std::uint8_t> middle_{1};  // shared: index | kFresh
  std::uint8_t front_ = 2;               // consumer only
};

}  // namespace craned::drivers::sick
