// A fixed-size histogram of durations in microseconds, for wake-up latency
// and cycle execution time: p50 / p99 / max without storing samples and
// without allocating (the bins live inside the object).
//
// Bins: 1 us wide from 0 to 9 999 us, then 1 ms wide up to 1 s; longer
// durations land in one overflow bin. max() is exact. A percentile is the
// upper edge of the bin that holds it, so it is never under-reported.
//
// Threads: add() on the control thread; the snapshot is read after the loop
// stopped (or copied through a queue). Real-time safe.
#pragma once

#include <array>
#include <cstdint>

namespace craned::daemon {

class LatencyHistogram {
 public:
  static constexpr int kFineBins = 10'000;                   ///< 1 us each: [0, 10 ms)
  static constexpr int kCoarseBins = 990;                    ///< 1 ms each: [10 ms, 1 s)
  static constexpr int kBins = kFineBins + kCoarseBins + 1;  ///< + overflow

  /// Records one duration, ns (negative counts as 0).
  void add(std::int64_t duration_ns);
  void clear();

  std::uint64_t count() const { return count_; }
  /// Longest duration recorded, us (0 when empty).
  double max_us() const { return static_cast<double>(max_ns_) * 1e-3; }
  /// The p-quantile, p in [0, 1], us (0 when empty): the upper edge of the
  /// bin holding the ceil(p * count)-th smallest sample, capped at max_us().
  double percentile_us(double p) const;

 private:
  static int bin_of(std::int64_t duration_ns);
  static double upper_edge_us(int bin);

  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

}  // namespace craned::daemon
