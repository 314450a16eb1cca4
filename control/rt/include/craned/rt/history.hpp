// A fixed-size ring of the newest N values pushed (the DelayCompensator's
// force and drive-sample history). No allocation: real-time safe.
#pragma once

#include <array>
#include <cstddef>

namespace craned::rt {

/// The newest N values pushed, fixed size (RT): at(0) is the newest.
template <class T, int N>
class History {
  static_assert(N > 0);

 public:
  void push(const T& v) {
    newest_ = (newest_ + 1) % N;
    ring_[static_cast<std::size_t>(newest_)] = v;
    if (size_ < N) ++size_;
  }
  /// 0 <= age < size().
  const T& at(int age) const { return ring_[static_cast<std::size_t>((newest_ - age + N) % N)]; }
  int size() const { return size_; }
  bool full() const { return size_ == N; }
  /// Forgets every value (the ring's storage is kept).
  void clear() {
    size_ = 0;
    newest_ = -1;
  }

 private:
  std::array<T, N> ring_{};
  int size_ = 0;
  int newest_ = -1;
};

}  // namespace craned::rt
