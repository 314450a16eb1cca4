// The stop-performance monitor's queues between the real-time loop and the
// monitor's thread (issue 13; docs/safe-distance.md, "The stop-performance
// monitor"):
//
//   loop -> monitor   StopItemQueue: one item per real braking that ended at
//                     rest (a StopRecord), and one per accepted reset of the
//                     region margins (who ordered it). Full: the item is
//                     dropped and counted (dropped), never waited for.
//   monitor -> loop   MarginQueue: a region's widened margins (reach and
//                     stop time); the loop applies them with
//                     StatePredictor::widen_region / widen_region_stop_time
//                     (never lowers a margin). Each update carries the number of
//                     resets the monitor had seen when it computed it; the
//                     loop ignores an update older than its own last reset
//                     (a stop judged before the reset must not widen again).
//
// Fixed size, lock-free (rt::SpscQueue); push from one thread, pop from one.
#pragma once

#include <atomic>
#include <cstdint>

#include "craned/dds/records.hpp"
#include "craned/rt/spsc_queue.hpp"
#include "craned/safety/stop_record.hpp"

namespace craned::daemon {

struct StopItem {
  enum class Kind : std::uint8_t { kStop, kReset };
  Kind kind = Kind::kStop;
  safety::StopRecord record;          ///< kStop
  char by[32] = {};                   ///< kReset: the command's (authenticated) sender
  std::uint64_t stamp_ns = 0;         ///< the loop's time of the cycle
  dds::Mode mode = dds::Mode::kIdle;  ///< the loop's mode then
};

struct MarginUpdate {
  int region = -1;
  double margin_m = 0.0;               ///< the region's reach margin
  double stop_time_margin_s = 0.0;     ///< the region's stop-time margin
  std::uint64_t reset_generation = 0;  ///< resets seen by the monitor when computed
};

using StopItemQueue = rt::SpscQueue<StopItem, 16>;
using MarginQueue = rt::SpscQueue<MarginUpdate, 64>;

struct StopChannels {
  StopItemQueue items;
  MarginQueue margins;
  /// Items the loop could not queue (the monitor thread reports new losses).
  std::atomic<std::uint64_t> items_dropped{0};
};

}  // namespace craned::daemon
