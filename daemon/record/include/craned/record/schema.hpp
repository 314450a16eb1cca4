// JSON Schemas for the recorder's channels, and the Foxglove LaserScan shape
// (so that Foxglove draws a recorded lidar scan).
//
// Foxglove reads a channel's JSON Schema to list its fields and accepts
// "type" only as one word ("number", "integer", "boolean", "string",
// "object", "array"), so number fields say "number" although a non-finite
// value is written as the string "NaN", "Infinity" or "-Infinity"
// (json_writer.hpp); every schema here says so in its "$comment".
//
// Threads: any (the recorder thread writes the messages).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "craned/record/json_writer.hpp"

namespace craned::record {

enum class JsonType {
  kNumber,   ///< double or float
  kInteger,  ///< integer
  kBoolean,
  kString,
  kTime,         ///< {"sec", "nsec"} (write_time)
  kNumberArray,  ///< [number, ...]
};

struct JsonField {
  std::string name;  ///< with its unit, e.g. "x_m"
  JsonType type = JsonType::kNumber;
  std::string description;  ///< e.g. "trolley position, m"
};

/// {"title": title, "type": "object", "properties": {...}, "required": [all]}
/// for a flat record. Names must be unique (std::invalid_argument).
std::string json_object_schema(std::string_view title, std::span<const JsonField> fields,
                               std::string_view description = {});

/// Writes ns as Foxglove's time object {"sec": ns / 1e9, "nsec": ns % 1e9}
/// (floor division: nsec is always in [0, 1e9)).
void write_time(JsonWriter& w, std::int64_t ns);

// ---- foxglove.LaserScan -------------------------------------------------------

/// "foxglove.LaserScan": Foxglove recognises the schema by this name.
inline constexpr std::string_view kLaserScanSchemaName = "foxglove.LaserScan";

/// The JSON Schema of foxglove.LaserScan (timestamp, frame_id, pose,
/// start_angle, end_angle, ranges, intensities), as Foxglove publishes it.
const std::string& laser_scan_json_schema();
/// The same with `extra` fields of the writer's own after Foxglove's (all
/// required; a name of Foxglove's or a repeated one: std::invalid_argument).
/// Foxglove still recognises it by the schema name and ignores the extras.
std::string laser_scan_json_schema(std::span<const JsonField> extra);

struct Pose3 {
  double x_m = 0.0, y_m = 0.0, z_m = 0.0;
  double qx = 0.0, qy = 0.0, qz = 0.0, qw = 1.0;  ///< orientation quaternion
};
/// A pose in the x-y plane: position and a rotation of yaw_rad about +z.
Pose3 planar_pose(double x_m, double y_m, double yaw_rad);

/// One scan as Foxglove draws it: ranges at equal angles from start to end
/// (counterclockwise about +z of `pose`, in frame `frame_id`).
struct LaserScanView {
  std::int64_t timestamp_ns = 0;
  std::string_view frame_id;
  Pose3 pose;
  double start_angle_rad = 0.0;
  double end_angle_rad = 0.0;
  std::span<const float> ranges_m;
  std::span<const float> intensities;  ///< empty, or one per range
};

/// Writes `scan` as a foxglove.LaserScan JSON object. A range with no echo
/// (NaN) is written "NaN", like every non-finite number.
void write_laser_scan(JsonWriter& w, const LaserScanView& scan);
/// Its fields only, into an object the caller opened (and closes after its
/// own extra fields).
void write_laser_scan_fields(JsonWriter& w, const LaserScanView& scan);

}  // namespace craned::record
