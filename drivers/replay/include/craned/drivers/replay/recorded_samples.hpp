// The recorded form of the driver samples (docs/replay.md, "Channels"): the
// topics, the JSON Schemas and the JSON of every field of the driver
// interface's structs (drivers/include/craned/drivers/types.hpp), written by
// the daemon's recorder (daemon/recording) and read back, bit for bit, by
// the replay drivers (replay_drivers.hpp) and crane-replay.
//
//   topic                                 schema                 what
//   /craned/swing_sensor/sample           craned.SwingSample     every read() of the swing sensor
//   /craned/range_scanner/<name>/scan     foxglove.LaserScan     every new scan (new sequence) of
//                                         (+ craned's fields)    the scanner named <name>
//   /craned/trolley_drive/feedback        craned.DriveFeedback   every read() of the drive
//   /craned/trolley_drive/command         craned.DriveCommand    every call the loop made on the
//                                                                drive (lifecycle, enable,
//                                                                force...)
//
// Each message's log time is the loop clock's ns when the driver delivered
// it (the read) or was called; the sample's own header.stamp_ns (when it
// was measured) is a field. Doubles and floats are written so that they read
// back to the same bits (craned/record/json_writer.hpp); NaN as "NaN".
//
// Threads: any (the recorder thread writes, start-up code reads).
#pragma once

#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>

#include "craned/drivers/scanner_mount.hpp"
#include "craned/drivers/types.hpp"
#include "craned/record/json_writer.hpp"

namespace craned::drivers::replay {

inline constexpr std::string_view kSwingTopic = "/craned/swing_sensor/sample";
inline constexpr std::string_view kDriveFeedbackTopic = "/craned/trolley_drive/feedback";
inline constexpr std::string_view kDriveCommandTopic = "/craned/trolley_drive/command";
/// "/craned/range_scanner/<name>/scan".
std::string scan_topic(std::string_view scanner_name);
inline constexpr std::string_view kScanTopicPrefix = "/craned/range_scanner/";
inline constexpr std::string_view kScanTopicSuffix = "/scan";

inline constexpr const char* kSwingSchemaName = "craned.SwingSample";
inline constexpr const char* kDriveFeedbackSchemaName = "craned.DriveFeedback";
inline constexpr const char* kDriveCommandSchemaName = "craned.DriveCommand";

/// One call the loop made on the drive.
struct DriveCommand {
  enum class Kind : std::uint8_t {
    kActivate,
    kDeactivate,
    kEnable,
    kDisable,
    kQuickStop,
    kFaultReset,
    kForce,     ///< value = force, N
    kVelocity,  ///< value = velocity, m/s
  };
  Kind kind = Kind::kForce;
  double value = 0.0;
  bool operator==(const DriveCommand&) const = default;
};
const char* to_string(DriveCommand::Kind k);

/// One scan with its scanner's pose (for Foxglove's drawing).
struct ScanSample {
  RangeScan scan;
  ScannerMount mount;
};

const std::string& swing_json_schema();
const std::string& drive_feedback_json_schema();
const std::string& drive_command_json_schema();
/// foxglove.LaserScan plus stamp_ns, sequence, valid, count, angle_start_rad,
/// angle_step_rad, range_min_m, range_max_m (the raw RangeScan fields).
const std::string& scan_json_schema();

void write_json(const SwingSample& s, record::JsonWriter& w);
void write_json(const DriveFeedback& f, record::JsonWriter& w);
void write_json(const DriveCommand& c, record::JsonWriter& w);
/// frame_id "trolley", pose = the mount, ranges = the count beams.
void write_json(const ScanSample& s, record::JsonWriter& w);

/// The struct back from its JSON. Throws std::runtime_error naming the
/// field when one is missing or has the wrong type or range.
SwingSample read_swing(const nlohmann::json& j);
DriveFeedback read_drive_feedback(const nlohmann::json& j);
DriveCommand read_drive_command(const nlohmann::json& j);
RangeScan read_scan(const nlohmann::json& j);

/// A number as JsonWriter writes it (a JSON number or "NaN", "Infinity",
/// "-Infinity"); throws std::runtime_error naming `key`.
double json_double(const nlohmann::json& j, const char* key);
float json_float(const nlohmann::json& v, const char* key);
std::uint64_t json_u64(const nlohmann::json& j, const char* key);
std::int64_t json_i64(const nlohmann::json& j, const char* key);
bool json_bool(const nlohmann::json& j, const char* key);

}  // namespace craned::drivers::replay
