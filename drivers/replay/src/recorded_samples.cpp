#include "craned/drivers/replay/recorded_samples.hpp"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "craned/record/schema.hpp"

namespace craned::drivers::replay {

using record::JsonField;
using record::JsonType;
using record::JsonWriter;

std::string scan_topic(std::string_view scanner_name) {
  return std::string(kScanTopicPrefix) + std::string(scanner_name) + std::string(kScanTopicSuffix);
}

const char* to_string(DriveCommand::Kind k) {
  switch (k) {
    case DriveCommand::Kind::kActivate:
      return "activate";
    case DriveCommand::Kind::kDeactivate:
      return "deactivate";
    case DriveCommand::Kind::kEnable:
      return "enable";
    case DriveCommand::Kind::kDisable:
      return "disable";
    case DriveCommand::Kind::kQuickStop:
      return "quick_stop";
    case DriveCommand::Kind::kFaultReset:
      return "fault_reset";
    case DriveCommand::Kind::kForce:
      return "force";
    case DriveCommand::Kind::kVelocity:
      return "velocity";
  }
  return "?";
}

namespace {

const std::vector<JsonField> kHeaderFields = {
    {"stamp_ns", JsonType::kInteger, "when the quantity was measured, loop clock ns"},
    {"sequence", JsonType::kInteger, "the source's sample counter"},
    {"valid", JsonType::kBoolean, "false: the source says the value must not be used"},
};

std::vector<JsonField> with_header(std::vector<JsonField> rest) {
  std::vector<JsonField> all = kHeaderFields;
  all.insert(all.end(), rest.begin(), rest.end());
  return all;
}

void write_header(const SampleHeader& h, JsonWriter& w) {
  w.field("stamp_ns", static_cast<std::int64_t>(h.stamp_ns))
      .field("sequence", static_cast<std::uint64_t>(h.sequence))
      .field("valid", h.valid);
}

[[noreturn]] void bad(const char* key, const std::string& why) {
  throw std::runtime_error(std::string("field ") + key + ": " + why);
}

const nlohmann::json& member(const nlohmann::json& j, const char* key) {
  if (!j.is_object()) bad(key, "the message is not a JSON object");
  const auto it = j.find(key);
  if (it == j.end()) bad(key, "missing");
  return *it;
}

double number_of(const nlohmann::json& v, const char* key) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const auto s = v.get<std::string>();
    if (s == "NaN") return std::numeric_limits<double>::quiet_NaN();
    if (s == "Infinity") return std::numeric_limits<double>::infinity();
    if (s == "-Infinity") return -std::numeric_limits<double>::infinity();
  }
  bad(key, "not a number: " + v.dump());
}

SampleHeader read_header(const nlohmann::json& j) {
  SampleHeader h;
  h.stamp_ns = json_i64(j, "stamp_ns");
  const std::uint64_t seq = json_u64(j, "sequence");
  if (seq > std::numeric_limits<std::uint32_t>::max()) bad("sequence", "beyond 32 bits");
  h.sequence = static_cast<std::uint32_t>(seq);
  h.valid = json_bool(j, "valid");
  return h;
}

}  // namespace

double json_double(const nlohmann::json& j, const char* key) {
  return number_of(member(j, key), key);
}

float json_float(const nlohmann::json& v, const char* key) {
  // The text is the shortest that strtof reads back to the float; read as a
  // double and rounded to float it is the same float (it has at most 9
  // significant digits, far from a midpoint between two floats).
  const double d = number_of(v, key);
  if (std::isfinite(d) && std::abs(d) > static_cast<double>(std::numeric_limits<float>::max())) {
    bad(key, "out of float range: " + v.dump());
  }
  return static_cast<float>(d);
}

std::uint64_t json_u64(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = member(j, key);
  if (!v.is_number_unsigned()) bad(key, "not an unsigned integer: " + v.dump());
  return v.get<std::uint64_t>();
}

std::int64_t json_i64(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = member(j, key);
  if (!v.is_number_integer()) bad(key, "not an integer: " + v.dump());
  if (v.is_number_unsigned() &&
      v.get<std::uint64_t>() >
          static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    bad(key, "beyond 63 bits: " + v.dump());
  }
  return v.get<std::int64_t>();
}

bool json_bool(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = member(j, key);
  if (!v.is_boolean()) bad(key, "not a boolean: " + v.dump());
  return v.get<bool>();
}

const std::string& swing_json_schema() {
  static const std::string s = record::json_object_schema(
      kSwingSchemaName,
      with_header(
          {{"theta_rad", JsonType::kNumber, "swing angle, positive with the payload ahead"}}),
      "One sample of the swing-angle sensor as the driver delivered it (drivers::SwingSample)");
  return s;
}

const std::string& drive_feedback_json_schema() {
  static const std::string s = record::json_object_schema(
      kDriveFeedbackSchemaName,
      with_header({{"position_m", JsonType::kNumber, "trolley position"},
                   {"velocity_mps", JsonType::kNumber, "trolley velocity"},
                   {"force_n", JsonType::kNumber, "actual force, else the last command"},
                   {"state", JsonType::kString,
                    "disabled, enabling, enabled, quick_stop or fault (drivers::DriveState)"},
                   {"state_code", JsonType::kInteger, "the same as its number (0..4)"},
                   {"fault_code", JsonType::kInteger, "driver-specific (CiA 301 EMCY), 0: none"}}),
      "The trolley drive's feedback as the driver delivered it (drivers::DriveFeedback)");
  return s;
}

const std::string& drive_command_json_schema() {
  static const std::string s = record::json_object_schema(
      kDriveCommandSchemaName,
      std::vector<JsonField>{
          {"kind", JsonType::kString,
           "activate, deactivate, enable, disable, quick_stop, fault_reset, force or velocity"},
          {"value", JsonType::kNumber, "force: N; velocity: m/s; else 0"}},
      "One call the control loop made on the trolley drive (drivers::TrolleyDrive)");
  return s;
}

const std::string& scan_json_schema() {
  static const std::string s = record::laser_scan_json_schema(with_header({
      {"count", JsonType::kInteger, "beams used (the length of ranges)"},
      {"angle_start_rad", JsonType::kNumber, "bearing of beam 0 in the scanner frame (float)"},
      {"angle_step_rad", JsonType::kNumber, "angle between beams (float)"},
      {"range_min_m", JsonType::kNumber, "closer returns are not trusted (float)"},
      {"range_max_m", JsonType::kNumber, "beyond this the scanner sees nothing (float)"},
  }));
  return s;
}

void write_json(const SwingSample& s, JsonWriter& w) {
  w.begin_object();
  write_header(s.header, w);
  w.field("theta_rad", s.theta_rad);
  w.end_object();
}

void write_json(const DriveFeedback& f, JsonWriter& w) {
  w.begin_object();
  write_header(f.header, w);
  w.field("position_m", f.position_m)
      .field("velocity_mps", f.velocity_mps)
      .field("force_n", f.force_n)
      .field("state", drivers::to_string(f.state))
      .field("state_code", static_cast<std::uint64_t>(f.state))
      .field("fault_code", static_cast<std::uint64_t>(f.fault_code));
  w.end_object();
}

void write_json(const DriveCommand& c, JsonWriter& w) {
  w.begin_object().field("kind", to_string(c.kind)).field("value", c.value).end_object();
}

void write_json(const ScanSample& s, JsonWriter& w) {
  const RangeScan& scan = s.scan;
  const int count = std::clamp(scan.count, 0, RangeScan::kMaxBeams);
  record::LaserScanView v;
  v.timestamp_ns = scan.header.stamp_ns;
  v.frame_id = "trolley";
  v.pose = record::planar_pose(s.mount.x_offset_m, s.mount.y_offset_m, s.mount.yaw_rad);
  v.start_angle_rad = static_cast<double>(scan.angle_start_rad);
  v.end_angle_rad = static_cast<double>(scan.angle_start_rad) +
                    static_cast<double>(scan.angle_step_rad) * std::max(count - 1, 0);
  v.ranges_m = std::span<const float>(scan.range_m.data(), static_cast<std::size_t>(count));
  w.begin_object();
  record::write_laser_scan_fields(w, v);
  write_header(scan.header, w);
  w.field("count", scan.count)
      .field("angle_start_rad", scan.angle_start_rad)
      .field("angle_step_rad", scan.angle_step_rad)
      .field("range_min_m", scan.range_min_m)
      .field("range_max_m", scan.range_max_m);
  w.end_object();
}

SwingSample read_swing(const nlohmann::json& j) {
  SwingSample s;
  s.header = read_header(j);
  s.theta_rad = json_double(j, "theta_rad");
  return s;
}

DriveFeedback read_drive_feedback(const nlohmann::json& j) {
  DriveFeedback f;
  f.header = read_header(j);
  f.position_m = json_double(j, "position_m");
  f.velocity_mps = json_double(j, "velocity_mps");
  f.force_n = json_double(j, "force_n");
  const std::uint64_t state = json_u64(j, "state_code");
  if (state > static_cast<std::uint64_t>(DriveState::kFault)) {
    bad("state_code", std::to_string(state) + " is not a drive state (0..4)");
  }
  f.state = static_cast<DriveState>(state);
  const std::uint64_t code = json_u64(j, "fault_code");
  if (code > std::numeric_limits<std::uint32_t>::max()) bad("fault_code", "beyond 32 bits");
  f.fault_code = static_cast<std::uint32_t>(code);
  return f;
}

DriveCommand read_drive_command(const nlohmann::json& j) {
  DriveCommand c;
  const nlohmann::json& k = member(j, "kind");
  if (!k.is_string()) bad("kind", "not a string: " + k.dump());
  const std::string kind = k.get<std::string>();
  bool known = false;
  for (int i = 0; i <= static_cast<int>(DriveCommand::Kind::kVelocity); ++i) {
    const auto candidate = static_cast<DriveCommand::Kind>(i);
    if (kind == to_string(candidate)) {
      c.kind = candidate;
      known = true;
    }
  }
  if (!known) bad("kind", "'" + kind + "' is not a drive command");
  c.value = json_double(j, "value");
  return c;
}

RangeScan read_scan(const nlohmann::json& j) {
  RangeScan s;
  s.header = read_header(j);
  const std::int64_t count = json_i64(j, "count");
  if (count < 0 || count > RangeScan::kMaxBeams) {
    bad("count", std::to_string(count) + " beams: must be in [0, " +
                     std::to_string(RangeScan::kMaxBeams) + "]");
  }
  s.count = static_cast<int>(count);
  s.angle_start_rad = json_float(member(j, "angle_start_rad"), "angle_start_rad");
  s.angle_step_rad = json_float(member(j, "angle_step_rad"), "angle_step_rad");
  s.range_min_m = json_float(member(j, "range_min_m"), "range_min_m");
  s.range_max_m = json_float(member(j, "range_max_m"), "range_max_m");
  const nlohmann::json& ranges = member(j, "ranges");
  if (!ranges.is_array() || ranges.size() != static_cast<std::size_t>(count)) {
    bad("ranges", "must be an array of count = " + std::to_string(count) + " numbers");
  }
  for (std::size_t i = 0; i < ranges.size(); ++i) s.range_m[i] = json_float(ranges[i], "ranges");
  return s;
}

}  // namespace craned::drivers::replay
