// The per-cycle record the control loop hands to the non-real-time side for
// the CSV log, the console status line and the run summary (the DDS
// publisher gets the record's `dds` fields as a dds::StateRecord through
// dds::RtChannels). Both are defined by one field table,
// craned/records/cycle_fields.hpp. Fixed size and trivially copyable: filled
// on the control thread's stack and pushed with SpscQueue::try_push; a full
// queue drops the record and the loop counts it.
//
// Threads: written by the control thread, read by the telemetry thread.
#pragma once

#include <cstdint>
#include <type_traits>

#include "craned/records/cycle_fields.hpp"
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
  kFaultEstimateInvalid =
      1u << 7,  ///< the state estimate is not finite or too old (never controlled on)
  kFaultController =
      1u << 8,  ///< the active controller failed loop.controller_fault_cycles in a row
  kFaultDriveCommandTimeout =
      1u << 9,  ///< the drive stopped itself: no command in time (EMCY 0x8250)
  kFaultDriveHeartbeat =
      1u << 10,  ///< the drive stopped itself: craned's heartbeat lost (EMCY 0x8130)
  kFaultOutsideEnvelope =
      1u << 11,  ///< the estimate left the learned envelope: the reach is no longer bounded
  kFaultRopeStale = 1u << 12,  ///< rope length (hoist.sensor): stale samples in a row
  kFaultRopeImplausible =
      1u << 13,  ///< rope length not finite, outside the hoist's range or faster than it
  kFaultRopeOutsideModel =
      1u << 14,  ///< rope length not one the learned model covers: the reach is not bounded
};
inline constexpr int kFaultFlagCount = 15;
/// The drive's fault codes (DriveFeedback::fault_code, CiA 301 EMCY codes)
/// that mean "the drive stopped by itself because craned went silent".
inline constexpr std::uint32_t kDriveCodeCommandTimeout = 0x8250;  ///< RPDO timeout
inline constexpr std::uint32_t kDriveCodeHeartbeat = 0x8130;       ///< heartbeat consumer
/// The flags after which the loop never controls again until a RESET: the
/// drive's own quick stop instead of any controller (the state or the
/// drive cannot be trusted).
inline constexpr std::uint32_t kFaultsQuickStop = kFaultDriveStale | kFaultDriveImplausible |
                                                  kFaultEstimateInvalid | kFaultController |
                                                  kFaultDriveCommandTimeout | kFaultDriveHeartbeat;
/// The flags that are the drive's own state: a RESET at rest re-arms the
/// drive (fault_reset, enable) and so clears them.
inline constexpr std::uint32_t kFaultsDriveOwn =
    kFaultDriveState | kFaultDriveCommandTimeout | kFaultDriveHeartbeat;
/// Short text for one flag ("swing sensor stale", ...).
const char* fault_flag_text(std::uint32_t flag);
/// Its key in the run summary's faults_by_cause ("swing_stale", ...).
const char* fault_flag_name(std::uint32_t flag);

/// One control cycle: every field of the cycle record's table
/// (craned/records/cycle_fields.hpp: type, unit and meaning of each; the
/// CSV log, the DDS State sample and its JSON are all derived from it).
struct CycleRecord {
  using Mode = safety::Mode;
  static constexpr bool kAlways = true;  ///< valid_if of the fields that are always meaningful
  CRANED_CYCLE_FIELDS(CRANED_RECORD_MEMBER_ALL)
};

static_assert(std::is_trivially_copyable_v<CycleRecord>);

using TelemetryQueue = rt::SpscQueue<CycleRecord, 512>;

}  // namespace craned::daemon
