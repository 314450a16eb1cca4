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
};
inline constexpr int kFaultFlagCount = 7;
/// Short text for one flag ("swing sensor stale", ...).
const char* fault_flag_text(std::uint32_t flag);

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
