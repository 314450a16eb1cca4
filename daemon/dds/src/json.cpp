#include "craned/dds/json.hpp"

#include "craned/dds/records.hpp"
#include "craned/json/json.hpp"
#include "craned/records/cycle_fields.hpp"

namespace craned::dds {
namespace {

using json::Json;

template <std::size_t N>
std::string text(const char (&s)[N]) {
  return std::string(text_view(s));
}

// One State member of each type.
Json value(double v) {
  return json::number(v);
}
Json value(std::uint64_t v) {
  return v;
}
Json value(std::uint32_t v) {
  return v;
}
Json value(bool v) {
  return v;
}
Json value(craned_Mode v) {
  return mode_name(v);
}

}  // namespace

std::string json_string(std::string_view s) {
  return json::dump_compact(Json(std::string(s)));
}

const char* mode_name(craned_Mode mode) {
  if (mode < craned_MODE_IDLE || mode > craned_MODE_ESTOP) return "?";
  return to_string(static_cast<Mode>(mode));
}

const char* event_kind_name(craned_EventKind kind) {
  if (kind < craned_EVENT_INFO || kind > craned_EVENT_STOP_HISTORY_ERROR) return "?";
  return to_string(static_cast<EventKind>(kind));
}

Json to_json_object(const craned_State& s) {
  Json j;
  j["crane_id"] = text(s.crane_id);
  records::for_each_dds_field(
      s, [&](const records::FieldInfo& f, const auto& v) { j[f.name] = value(v); });
  return j;
}

Json to_json_object(const craned_Event& e) {
  Json j;
  j["crane_id"] = text(e.crane_id);
  j["stamp_ns"] = e.stamp_ns;
  j["sequence"] = e.sequence;
  j["kind"] = event_kind_name(e.kind);
  j["mode_from"] = mode_name(e.mode_from);
  j["mode_to"] = mode_name(e.mode_to);
  j["x_m"] = json::number(e.x_m);
  j["v_mps"] = json::number(e.v_mps);
  j["theta_rad"] = json::number(e.theta_rad);
  j["theta_dot_radps"] = json::number(e.theta_dot_radps);
  j["value"] = json::number(e.value);
  j["command_sequence"] = e.command_sequence;
  j["command_sender"] = text(e.command_sender);
  j["reason"] = text(e.reason);
  j["obstacle_present"] = e.obstacle_present;
  j["obstacle_distance_m"] = json::number(e.obstacle_distance_m);
  j["zone_length_m"] = json::number(e.zone_length_m);
  return j;
}

std::string to_json(const craned_State& s) {
  return json::dump_compact(to_json_object(s));
}

std::string to_json(const craned_Event& e) {
  return json::dump_compact(to_json_object(e));
}

}  // namespace craned::dds
