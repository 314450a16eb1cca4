#include "craned/daemon/latency_histogram.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace craned::daemon {

int LatencyHistogram::bin_of(std::int64_t duration_ns) {
  const std::int64_t us = duration_ns / 1000;
  if (us < kFineBins) return static_cast<int>(us);
  const std::int64_t ms = us / 1000;  // >= 10
  if (ms < 10 + kCoarseBins) return kFineBins + static_cast<int>(ms - 10);
  return kBins - 1;
}

double LatencyHistogram::upper_edge_us(int bin) {
  if (bin < kFineBins) return bin + 1.0;
  if (bin < kFineBins + kCoarseBins) return (10.0 + (bin - kFineBins) + 1.0) * 1000.0;
  return std::numeric_limits<double>::infinity();
}

void LatencyHistogram::add(std::int64_t duration_ns) {
  if (duration_ns < 0) duration_ns = 0;
  ++bins_[static_cast<std::size_t>(bin_of(duration_ns))];
  ++count_;
  max_ns_ = std::max(max_ns_, duration_ns);
}

void LatencyHistogram::clear() {
  bins_.fill(0);
  count_ = 0;
  max_ns_ = 0;
}

double LatencyHistogram::percentile_us(double p) const {
  if (count_ == 0) return 0.0;
  p = std::clamp(p, 0.0, 1.0);
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[static_cast<std::size_t>(b)];
    if (seen >= rank) return std::min(upper_edge_us(b), max_us());
  }
  return max_us();
}

}  // namespace craned::daemon
