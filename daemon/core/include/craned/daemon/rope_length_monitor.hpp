// The rope length stream (the hoist's rope_length_sensor), judged once per
// control cycle like the other streams: staleness from the sample's header
// (FreshnessMonitor: late, repeated, invalid; max_stale_cycles stale in a row
// trip it), plausibility of a new sample's value (finite; within the hoist's
// range crane.hoist [min_length_m, max_length_m] widened by margin_m; moved
// since the last plausible sample by at most speed_max_mps x the time between
// their stamps + margin_m), and whether the length is one the learned
// safe-distance model covers (|l - crane.rope_length_m| <=
// covered_tolerance_m). The control loop raises kFaultRopeStale,
// kFaultRopeImplausible and kFaultRopeOutsideModel from it: the same fault
// handling as the swing encoder (the supervisor latches FAULT and brakes).
//
// Threads: the control thread only. Real-time safe (no allocation).
#pragma once

#include "craned/daemon/sample_monitor.hpp"
#include "craned/drivers/rope_length.hpp"
#include "craned/model/crane_params.hpp"

namespace craned::daemon {

struct RopeLengthLimits {
  double min_length_m = 0.0;
  double max_length_m = 0.0;
  double speed_max_mps = 0.0;
  double margin_m = 0.0;
  double model_length_m = 0.0;       ///< the rope length the learned model is for
  double covered_tolerance_m = 0.0;  ///< ... and how far from it it still covers
};

/// The limits of `crane` (crane.hoist, crane.rope_length_m) with the
/// daemon's hoist.margin_m and hoist.covered_tolerance_m.
RopeLengthLimits rope_length_limits(const CraneParams& crane, double margin_m,
                                    double covered_tolerance_m);

class RopeLengthMonitor {
 public:
  RopeLengthMonitor() = default;
  RopeLengthMonitor(const RopeLengthLimits& limits, FreshnessLimits freshness)
      : limits_(limits), freshness_(freshness) {}

  struct Verdict {
    SampleStatus status = SampleStatus::kMissing;
    bool fresh = false;          ///< a new, valid, plausible sample
    bool implausible = false;    ///< a new, valid sample whose value cannot be
    bool outside_model = false;  ///< fresh, but not a length the learned model covers
  };

  /// RT. This cycle's sample.
  Verdict check(const drivers::RopeLengthSample& sample, TimeNs now_ns);
  bool tripped() const { return freshness_.tripped(); }
  /// The last plausible length (crane.rope_length_m's model length before one).
  double length_m() const { return have_length_ ? length_m_ : limits_.model_length_m; }
  const FreshnessMonitor& freshness() const { return freshness_; }
  const RopeLengthLimits& limits() const { return limits_; }

 private:
  bool plausible(const drivers::RopeLengthSample& sample) const;

  RopeLengthLimits limits_;
  FreshnessMonitor freshness_;
  bool have_length_ = false;
  double length_m_ = 0.0;
  TimeNs length_stamp_ns_ = 0;
};

}  // namespace craned::daemon
