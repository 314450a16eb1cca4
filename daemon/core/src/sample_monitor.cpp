#include "craned/daemon/sample_monitor.hpp"

#include <limits>

namespace craned::daemon {

const char* to_string(SampleStatus s) {
  switch (s) {
    case SampleStatus::kFresh:
      return "fresh";
    case SampleStatus::kMissing:
      return "missing";
    case SampleStatus::kInvalid:
      return "invalid";
    case SampleStatus::kRepeated:
      return "repeated";
    case SampleStatus::kLate:
      return "late";
    case SampleStatus::kFuture:
      return "future";
  }
  return "?";
}

SampleStatus FreshnessMonitor::count(SampleStatus s) {
  last_ = s;
  if (s == SampleStatus::kFresh) {
    stale_in_row_ = 0;
  } else {
    ++stale_total_;
    if (stale_in_row_ < std::numeric_limits<int>::max()) ++stale_in_row_;
  }
  return s;
}

SampleStatus FreshnessMonitor::check(bool have_sample, const drivers::SampleHeader& header,
                                     TimeNs now_ns, bool usable) {
  if (!have_sample) return count(SampleStatus::kMissing);
  // Sequence numbers wrap; the signed difference tells newer from older.
  const auto advance = static_cast<std::int32_t>(header.sequence - last_sequence_);
  if (seen_ && advance <= 0) return count(SampleStatus::kRepeated);
  if (seen_ && advance > 1) lost_total_ += static_cast<std::uint64_t>(advance - 1);
  seen_ = true;
  last_sequence_ = header.sequence;
  if (!header.valid || !usable) return count(SampleStatus::kInvalid);
  if (header.stamp_ns > now_ns) return count(SampleStatus::kFuture);
  if (now_ns - header.stamp_ns > limits_.max_age_ns) return count(SampleStatus::kLate);
  return count(SampleStatus::kFresh);
}

}  // namespace craned::daemon
