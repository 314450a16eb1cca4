#include "craned/record/schema.hpp"

#include <cmath>
#include <set>
#include <stdexcept>

namespace craned::record {

namespace {

void field_schema(JsonWriter& w, const JsonField& f);  // one property's schema

constexpr std::string_view kNonFiniteComment =
    "craned: a non-finite number is written as the string \"NaN\", \"Infinity\" or \"-Infinity\"";

void number(JsonWriter& w, std::string_view description) {
  w.begin_object().field("type", "number");
  if (!description.empty()) w.field("description", description);
  w.end_object();
}

void time_schema(JsonWriter& w, std::string_view description) {
  w.begin_object().field("type", "object").field("title", "time");
  if (!description.empty()) w.field("description", description);
  w.key("properties").begin_object();
  w.key("sec").begin_object().field("type", "integer").field("minimum", 0).end_object();
  w.key("nsec")
      .begin_object()
      .field("type", "integer")
      .field("minimum", 0)
      .field("maximum", 999'999'999)
      .end_object();
  w.end_object();
  w.key("required").begin_array().value("sec").value("nsec").end_array();
  w.end_object();
}

void object_of_numbers(JsonWriter& w, std::string_view title, std::string_view description,
                       std::initializer_list<std::pair<const char*, const char*>> fields) {
  w.begin_object().field("title", title).field("description", description);
  w.field("type", "object");
  w.key("properties").begin_object();
  for (const auto& [name, desc] : fields) {
    w.key(name);
    number(w, desc);
  }
  w.end_object();
  w.key("required").begin_array();
  for (const auto& f : fields) w.value(f.first);
  w.end_array();
  w.end_object();
}

}  // namespace

std::string json_object_schema(std::string_view title, std::span<const JsonField> fields,
                               std::string_view description) {
  std::set<std::string> names;
  for (const JsonField& f : fields) {
    if (f.name.empty() || !names.insert(f.name).second) {
      throw std::invalid_argument("json_object_schema(" + std::string(title) + "): field name \"" +
                                  f.name + "\" is empty or repeated");
    }
  }
  std::string out;
  JsonWriter w(out);
  w.begin_object().field("title", title).field("$comment", kNonFiniteComment);
  if (!description.empty()) w.field("description", description);
  w.field("type", "object");
  w.key("properties").begin_object();
  for (const JsonField& f : fields) {
    w.key(f.name);
    field_schema(w, f);
  }
  w.end_object();
  w.key("required").begin_array();
  for (const JsonField& f : fields) w.value(f.name);
  w.end_array();
  w.end_object();
  return out;
}

namespace {

void field_schema(JsonWriter& w, const JsonField& f) {
  switch (f.type) {
    case JsonType::kTime:
      time_schema(w, f.description);
      return;
    case JsonType::kNumberArray:
      w.begin_object().field("type", "array");
      w.key("items").begin_object().field("type", "number").end_object();
      break;
    case JsonType::kNumber:
      w.begin_object().field("type", "number");
      break;
    case JsonType::kInteger:
      w.begin_object().field("type", "integer");
      break;
    case JsonType::kBoolean:
      w.begin_object().field("type", "boolean");
      break;
    case JsonType::kString:
      w.begin_object().field("type", "string");
      break;
  }
  if (!f.description.empty()) w.field("description", f.description);
  w.end_object();
}

}  // namespace

void write_time(JsonWriter& w, std::int64_t ns) {
  std::int64_t sec = ns / 1'000'000'000;
  std::int64_t nsec = ns % 1'000'000'000;
  if (nsec < 0) {
    nsec += 1'000'000'000;
    --sec;
  }
  w.begin_object().field("sec", sec).field("nsec", nsec).end_object();
}

namespace {

std::string laser_scan_schema_text(std::span<const JsonField> extra) {
  {
    std::string out;
    JsonWriter w(out);
    w.begin_object()
        .field("title", kLaserScanSchemaName)
        .field("description", "One scan of a planar laser range finder")
        .field("$comment", kNonFiniteComment)
        .field("type", "object");
    w.key("properties").begin_object();
    w.key("timestamp");
    time_schema(w, "Time of the scan");
    w.key("frame_id").begin_object().field("type", "string");
    w.field("description", "Frame the pose is given in").end_object();
    w.key("pose").begin_object().field("title", "foxglove.Pose");
    w.field(
        "description",
        "Origin of the scan in frame_id; the beams lie in its x-y plane, angles counterclockwise "
        "about +z from +x");
    w.field("type", "object");
    w.key("properties").begin_object();
    w.key("position");
    object_of_numbers(w, "foxglove.Vector3", "Position, m",
                      {{"x", "x, m"}, {"y", "y, m"}, {"z", "z, m"}});
    w.key("orientation");
    object_of_numbers(w, "foxglove.Quaternion", "Orientation",
                      {{"x", "x"}, {"y", "y"}, {"z", "z"}, {"w", "w"}});
    w.end_object();
    w.key("required").begin_array().value("position").value("orientation").end_array();
    w.end_object();
    w.key("start_angle");
    number(w, "Bearing of the first beam, rad");
    w.key("end_angle");
    number(w, "Bearing of the last beam, rad");
    w.key("ranges").begin_object().field("type", "array");
    w.key("items").begin_object().field("type", "number").end_object();
    w.field("description", "Range of each beam, m, at equal angles from start_angle to end_angle");
    w.end_object();
    w.key("intensities").begin_object().field("type", "array");
    w.key("items").begin_object().field("type", "number").end_object();
    w.field("description", "Intensity of each beam (empty when the scanner gives none)");
    w.end_object();
    for (const JsonField& f : extra) {
      w.key(f.name);
      field_schema(w, f);
    }
    w.end_object();
    w.key("required").begin_array();
    for (const char* f :
         {"timestamp", "frame_id", "pose", "start_angle", "end_angle", "ranges", "intensities"}) {
      w.value(f);
    }
    for (const JsonField& f : extra) w.value(f.name);
    w.end_array();
    w.end_object();
    return out;
  }
}

}  // namespace

const std::string& laser_scan_json_schema() {
  static const std::string schema = laser_scan_schema_text({});
  return schema;
}

std::string laser_scan_json_schema(std::span<const JsonField> extra) {
  std::set<std::string> names = {"timestamp", "frame_id", "pose",       "start_angle",
                                 "end_angle", "ranges",   "intensities"};
  for (const JsonField& f : extra) {
    if (f.name.empty() || !names.insert(f.name).second) {
      throw std::invalid_argument("laser_scan_json_schema: extra field name \"" + f.name +
                                  "\" is empty or repeated");
    }
  }
  return laser_scan_schema_text(extra);
}

Pose3 planar_pose(double x_m, double y_m, double yaw_rad) {
  Pose3 p;
  p.x_m = x_m;
  p.y_m = y_m;
  p.qz = std::sin(0.5 * yaw_rad);
  p.qw = std::cos(0.5 * yaw_rad);
  return p;
}

void write_laser_scan(JsonWriter& w, const LaserScanView& scan) {
  w.begin_object();
  write_laser_scan_fields(w, scan);
  w.end_object();
}

void write_laser_scan_fields(JsonWriter& w, const LaserScanView& scan) {
  w.key("timestamp");
  write_time(w, scan.timestamp_ns);
  w.field("frame_id", scan.frame_id);
  w.key("pose").begin_object();
  w.key("position")
      .begin_object()
      .field("x", scan.pose.x_m)
      .field("y", scan.pose.y_m)
      .field("z", scan.pose.z_m)
      .end_object();
  w.key("orientation")
      .begin_object()
      .field("x", scan.pose.qx)
      .field("y", scan.pose.qy)
      .field("z", scan.pose.qz)
      .field("w", scan.pose.qw)
      .end_object();
  w.end_object();
  w.field("start_angle", scan.start_angle_rad).field("end_angle", scan.end_angle_rad);
  w.key("ranges").begin_array();
  for (const float r : scan.ranges_m) w.value(r);
  w.end_array();
  w.key("intensities").begin_array();
  for (const float i : scan.intensities) w.value(i);
  w.end_array();
}

}  // namespace craned::record
