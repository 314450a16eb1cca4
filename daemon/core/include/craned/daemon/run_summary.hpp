// The figures of a run, computed on the non-real-time side from the
// CycleRecords, with the definitions of crane-scenario
// (craned/safety/offline/scenario.hpp, ScenarioSummary) so that the two can be
// compared key by key:
//
//   brake_time_s           t of the first cycle that took the braking decision
//   brake_velocity_mps     v at that cycle
//   zone_length_m          the danger zone's length L at that cycle
//   stop_position_m        x at the first cycle at rest after the decision (else x at the end)
//   stop_time_s            decision to that cycle
//   min_clearance_m        nearest obstacle face - the expanded payload's front edge
//                          (x + l sin theta + w (1+K) / 2), smallest over the run
//   collision              min_clearance_m < 0
//   max_swing_rad          largest |theta|; max_swing_braking_rad: from the decision to rest
//
// With the simulated drivers the state is the world's TRUE state and the
// obstacle faces are the world's obstacles (as crane-scenario uses its plant
// and obstacle list). With real drivers there is no truth: the loop's
// estimated state and the tracked obstacle distance are used instead.
// crane-scenario also looks between the cycles (10 samples per period) for
// the swing and the clearance; this accumulator sees the cycles only.
//
// Threads: the telemetry thread (allocates nothing per record, but is not RT).
#pragma once

#include <array>
#include <optional>
#include <string>

#include "craned/daemon/latency_histogram.hpp"
#include "craned/daemon/telemetry.hpp"
#include "craned/drivers/sim/world.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/safety/offline/scenario.hpp"

namespace craned::daemon {

class SummaryAccumulator {
 public:
  /// `world`: the simulated hall's obstacles (nullptr with real drivers);
  /// `corridor_half_width_m`: obstacles laterally outside it are not counted.
  SummaryAccumulator(const CraneParams& crane, const safety::SafetySettings& safety,
                     const drivers::sim::SimWorldConfig* world, double corridor_half_width_m);

  void add(const CycleRecord& r);
  /// The figures so far (stop_position_m at the last x when the run ended
  /// before rest).
  safety::ScenarioSummary summary() const;
  std::uint64_t records() const { return records_; }

 private:
  double nearest_face(double t_s, double x_m) const;

  CraneParams crane_;
  safety::RestCriterion rest_;
  double half_width_m_;
  std::optional<drivers::sim::SimWorldConfig> world_;
  double corridor_half_width_m_;
  safety::ScenarioSummary s_;
  bool braking_ = false, stopped_ = false;
  double brake_t_ = 0.0;
  double last_x_ = 0.0;
  std::uint64_t records_ = 0;
};

/// Timing figures and the outcome of the loop for the summary.
struct LoopTiming {
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;
  const LatencyHistogram* latency = nullptr;
  const LatencyHistogram* exec = nullptr;
  safety::Mode final_mode = safety::Mode::kIdle;  ///< the supervisor's mode at the end
  /// Raises of each fault input (index = FaultFlag bit; LoopCounters::faults_raised).
  std::array<std::uint64_t, kFaultFlagCount> faults_raised{};
};

/// One JSON object: the keys of crane-scenario's summary, then cycles,
/// overruns, latency_us_p50/p99/max, exec_us_p50/p99/max, final_mode ("IDLE",
/// ... "FAULT", "ESTOP"), faults_by_cause ({"swing_stale": n, ...}: how
/// often each fault input was raised, every cause listed), version (project
/// version) and git_describe (craned/version/version.hpp).
std::string summary_json(const safety::ScenarioSummary& s, const LoopTiming& timing);

}  // namespace craned::daemon
