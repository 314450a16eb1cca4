// What the control loop hands to the metrics thread (craned/metrics, the
// Prometheus endpoint): the loop's counters, and one MetricsRecord per cycle
// with that cycle's timing, mode and fault inputs plus a copy of the
// counters. Everything is cumulative except the per-cycle timing, so a
// record that the full queue dropped loses only its two histogram samples
// (the next record carries every count on).
//
// Threads: LoopCounters is written by the control thread and read by the
// start-up thread after run() returned; MetricsRecord is filled on the
// control thread's stack and pushed with SpscQueue::try_push (no allocation,
// no lock: RT), popped by the metrics thread.
#pragma once

#include <array>
#include <cstdint>
#include <type_traits>

#include "craned/daemon/telemetry.hpp"
#include "craned/rt/spsc_queue.hpp"
#include "craned/safety/supervisor.hpp"

namespace craned::daemon {

/// Reasons of a braking decision (safety::BrakeReason, kNone included).
inline constexpr int kBrakeReasonCount = static_cast<int>(safety::BrakeReason::kUncovered) + 1;

struct LoopCounters {
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;
  std::uint64_t skipped_releases = 0;
  std::uint64_t state_records_dropped = 0;  ///< DDS state queue full
  std::uint64_t event_records_dropped = 0;  ///< DDS event queue full
  std::uint64_t telemetry_dropped = 0;      ///< telemetry queue full
  std::uint64_t metrics_dropped = 0;        ///< metrics queue full (set_metrics_queue)
  std::uint64_t commands = 0;               ///< taken from the command queue
  std::uint64_t commands_invalid = 0;       ///< of those: an unknown kind (dropped, answered)
  std::uint64_t swing_stale = 0;            ///< stale cycles, per stream
  std::uint64_t scanner_stale = 0;
  std::uint64_t drive_stale = 0;
  std::uint64_t swing_lost = 0;  ///< samples skipped by the sequence, per stream
  std::uint64_t scanner_lost = 0;
  std::uint64_t drive_lost = 0;
  std::uint64_t estimator_reinitialisations = 0;  ///< after a gap or a non-finite estimate
  std::uint64_t carries_cut = 0;                ///< carries cut to max_horizon_s (DelayCompensator)
  std::uint64_t supervisor_events_dropped = 0;  ///< more events in one cycle than EventList holds
  std::uint64_t drive_quick_stops = 0;          ///< quick stops the loop ordered
  // The stop-performance monitor (stop_channels.hpp).
  std::uint64_t stops_recorded = 0;   ///< real brakings that ended at rest, queued
  std::uint64_t stops_abandoned = 0;  ///< brakings not judged (quick stop, invalid estimate, ...)
  std::uint64_t stops_dropped = 0;    ///< stop / reset items the full queue could not take
  std::uint64_t stop_margins_applied = 0;  ///< region margins widened from the monitor
  std::uint64_t stop_margins_resets = 0;   ///< RESET_STOP_MARGINS applied
  /// Raises of each fault input (index = the FaultFlag's bit).
  std::array<std::uint64_t, kFaultFlagCount> faults_raised{};
  /// Braking decisions (CycleOutput::braking_started), by reason (index =
  /// safety::BrakeReason; kNone stays 0).
  std::array<std::uint64_t, kBrakeReasonCount> brake_decisions{};
};

/// One cycle for the metrics thread.
struct MetricsRecord {
  double latency_us = 0.0;  ///< wake-up latency of this cycle (CycleRecord::latency_us)
  double exec_us = 0.0;     ///< its execution time (CycleRecord::exec_us)
  safety::Mode mode = safety::Mode::kIdle;  ///< the supervisor's mode after it
  std::uint32_t fault_flags = 0;            ///< the fault inputs raised in it (FaultFlag bits)
  std::uint32_t homing = 2;                 ///< the position reference (HomingState; 2 homed)
  LoopCounters counters;                    ///< after it (cycles counts it)
};

static_assert(std::is_trivially_copyable_v<MetricsRecord>);

/// About 12 s of slack at 20 Hz for a stalled metrics thread (about 90 KB:
/// allocate it once at start-up).
using MetricsQueue = rt::SpscQueue<MetricsRecord, 256>;

}  // namespace craned::daemon
