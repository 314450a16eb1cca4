// sick-sim --replay: a recording's scans (MCAP, schema foxglove.LaserScan,
// JSON encoding, as craned's recorder writes them) turned into the ranges
// and geometry of CoLa A scan telegrams.
//
// The DIST1 channel of an LMS1xx telegram carries whole millimetres (scale
// factor 1.0, 16 bits): a recorded range r m goes out as round(1000 r) mm,
// so the driver delivers it within 0.5 mm. A range of 0, NaN, +-Infinity
// or null is "no echo" (0 in the telegram); a positive range below 0.5 mm
// goes out as 1 mm (0 would mean no echo). Negative ranges and ranges above
// 65.535 m (not representable) are errors. The angles go out in 1/10000 deg:
// start = start_angle + 90 deg (the scanner's x axis at +90 deg, as on an
// LMS1xx and as sick-sim's simulated scans), step = (end_angle -
// start_angle) / (ranges - 1).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sim_world.hpp"

namespace craned::sicksim {

struct ReplayScan {
  std::uint64_t log_time_ns = 0;  ///< the message's log time: the replay's pace
  TelegramGeometry geometry;
  std::vector<std::uint32_t> ranges_mm;
};

struct Replay {
  std::string topic;
  std::vector<ReplayScan> scans;  ///< in log-time order (stable for equal times)
};

/// One recorded range (m) as the telegram's mm (see above). Throws
/// std::runtime_error naming the value.
std::uint32_t range_to_mm(double range_m);

/// One foxglove.LaserScan JSON message. Throws std::runtime_error naming the
/// field and the value.
ReplayScan parse_laser_scan(std::string_view json);

/// Every foxglove.LaserScan message of `path` on `topic`; with an empty
/// `topic`, of the file's only foxglove.LaserScan channel. Throws
/// std::runtime_error naming the file and: the channels to choose from
/// (several and no topic), the topic (not there, or not a LaserScan), the
/// message (index and log time) and field of a bad scan, or no scan at all.
Replay load_replay(const std::string& path, const std::string& topic);

}  // namespace craned::sicksim
