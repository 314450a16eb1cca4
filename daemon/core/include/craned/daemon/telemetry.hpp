// The per-cycle record the control loop hands to the non-real-time side for
// the CSV log, the console status line and the run summary (the DDS
// publisher gets its own dds::StateRecord through dds::RtChannels). Fixed
// size and trivially copyable: filled on the control thread's stack and
// pushed with SpscQueue::try_push; a full queue drops the record and the
// loop counts it.
//
// Threads: written by the control thread, read by the telemetry thread.
#pragma once

#include <cstdint>

#include "craned/rt/spsc_queue.hpp"
#include "craned/safety/supervisor.hpp"

namespace craned::daemon {

/// Why the loop raised the fault input (bits of CycleRecord::fault_flags).
enum FaultFlag : std::uint32_t {
  kFaultSwingStale = 1u << 0,        ///< encoder: max_stale_cycles stale samples in a row
  kFaultSwingImplausible = 1u << 1,  ///< encoder: |theta| or its step out of bounds
  kFaultScannerStale = 1u << 2,      ///< lidar: stale or degraded scans in a row
  kFaultDriveStale = 1u << 3,        ///< drive feedback stale
  kFaultDriveImplausible = 1u << 4,  ///< |v| or x out of bounds
  kFaultDriveState = 1u << 5,        ///< the drive is not enabled (tripped, disabled)
  kFaultOverruns = 1u << 6,          ///< overrun_fault_count overruns in a row
};
inline constexpr int kFaultFlagCount = 7;
/// Short text for one flag ("swing sensor stale", ...).
const char* fault_flag_text(std::uint32_t flag);

struct CycleRecord {
  std::uint64_t cycle = 0;
  double t_s = 0.0;  ///< since the loop's start (the first release)
  safety::Mode mode = safety::Mode::kIdle;
  // The state the cycle used (drive feedback + swing observer).
  double x_m = 0.0;
  double v_mps = 0.0;
  double theta_rad = 0.0;
  double theta_dot_radps = 0.0;
  double theta_measured_rad = 0.0;  ///< the encoder's last sample
  double force_n = 0.0;             ///< commanded for the next period
  // Safety.
  bool braking_started = false;
  bool obstacle_present = false;
  double obstacle_distance_m = 0.0;
  double obstacle_velocity_mps = 0.0;
  double zone_length_m = 0.0;
  double x_d_m = 0.0;
  double predicted_reach_m = 0.0;
  bool has_target = false;
  double target_m = 0.0;
  bool at_rest = false;
  std::uint32_t fault_flags = 0;
  // Timing of this cycle.
  double latency_us = 0.0;     ///< wake-up - release
  double exec_us = 0.0;        ///< wake-up to the end of the cycle's work
  double solve_us = 0.0;       ///< SafetyCycle::step
  double command_us = 0.0;     ///< the solve's start to the drive's command written (0: none)
  // Delay compensation: the samples' ages at the cycle's time, and how far
  // beyond it the controllers' state was carried (to the force's acting time).
  double drive_age_ms = 0.0;
  double swing_age_ms = 0.0;
  double lead_ms = 0.0;
  std::uint64_t overruns = 0;  ///< so far
  // The simulated world's true state at the cycle (sim drivers only).
  bool has_truth = false;
  double world_t_s = 0.0;  ///< the world's time (s since its epoch)
  double true_x_m = 0.0;
  double true_v_mps = 0.0;
  double true_theta_rad = 0.0;
  double true_theta_dot_radps = 0.0;
};

using TelemetryQueue = rt::SpscQueue<CycleRecord, 512>;

}  // namespace craned::daemon
