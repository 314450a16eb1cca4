// Staleness of a sensor stream, judged once per control cycle from the
// sample's own header: a sample is fresh only when it is valid, newer than
// the last one (its sequence advanced), not older than max_age and not from
// the future. Anything else is stale; a skipped read is stale too. After
// max_stale_cycles stale cycles in a row the stream is "tripped": the cycle
// passes that to the supervisor as a sensor fault.
//
// Threads: the control thread only. Real-time safe.
#pragma once

#include <cstdint>

#include "craned/drivers/types.hpp"

namespace craned::daemon {

using drivers::TimeNs;

struct FreshnessLimits {
  TimeNs max_age_ns = 100'000'000;  ///< a sample older than this is late
  int max_stale_cycles = 3;         ///< this many stale cycles in a row trip the stream
};

enum class SampleStatus : std::uint8_t {
  kFresh = 0,
  kMissing,   ///< no sample read this cycle (driver had none yet)
  kInvalid,   ///< the source flagged it invalid, or its content is unusable
  kRepeated,  ///< same (or an older) sequence as last cycle
  kLate,      ///< older than max_age
  kFuture,    ///< stamped after now: clock mismatch
};

const char* to_string(SampleStatus s);

class FreshnessMonitor {
 public:
  FreshnessMonitor() = default;
  explicit FreshnessMonitor(FreshnessLimits limits) : limits_(limits) {}

  /// Judges this cycle's sample; `have_sample` false when the read gave none;
  /// `usable` false when a new sample's content cannot be used (e.g. a scan
  /// that saw too little of the corridor): it then counts as invalid.
  SampleStatus check(bool have_sample, const drivers::SampleHeader& header, TimeNs now_ns,
                     bool usable = true);
  /// Same, for a cycle in which the driver was not read at all.
  SampleStatus miss() { return count(SampleStatus::kMissing); }

  /// Stale cycles in a row (0 after a fresh sample).
  int stale_cycles() const { return stale_in_row_; }
  bool tripped() const { return stale_in_row_ >= limits_.max_stale_cycles; }
  std::uint64_t stale_total() const { return stale_total_; }
  /// Samples skipped according to the sequence (lost in between).
  std::uint64_t lost_total() const { return lost_total_; }
  SampleStatus last_status() const { return last_; }
  const FreshnessLimits& limits() const { return limits_; }

 private:
  SampleStatus count(SampleStatus s);

  FreshnessLimits limits_;
  bool seen_ = false;
  std::uint32_t last_sequence_ = 0;
  // Before the first sample the stream counts as stale: a sensor that never
  // answers trips after max_stale_cycles like one that stopped.
  int stale_in_row_ = 0;
  std::uint64_t stale_total_ = 0;
  std::uint64_t lost_total_ = 0;
  SampleStatus last_ = SampleStatus::kMissing;
};

}  // namespace craned::daemon
