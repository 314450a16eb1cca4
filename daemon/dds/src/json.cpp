#include "craned/dds/json.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "craned/dds/records.hpp"

namespace craned::dds {
namespace {

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

template <std::size_t N>
std::string text(const char (&s)[N]) {
  return json_string(text_view(s));
}

// Appends `"key":value` with a separating comma.
class Object {
 public:
  Object& raw(const char* key, const std::string& value) {
    out_ += out_.empty() ? "{" : ",";
    out_ += "\"";
    out_ += key;
    out_ += "\":";
    out_ += value;
    return *this;
  }
  Object& num(const char* key, double v) { return raw(key, number(v)); }
  Object& u64(const char* key, unsigned long long v) { return raw(key, std::to_string(v)); }
  Object& str(const char* key, const char* v) { return raw(key, json_string(v)); }
  Object& boolean(const char* key, bool v) { return raw(key, v ? "true" : "false"); }
  std::string done() { return out_ + "}"; }

 private:
  std::string out_;
};

}  // namespace

std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

const char* mode_name(craned_Mode mode) {
  if (mode < craned_MODE_IDLE || mode > craned_MODE_ESTOP) return "?";
  return to_string(static_cast<Mode>(mode));
}

const char* event_kind_name(craned_EventKind kind) {
  if (kind < craned_EVENT_INFO || kind > craned_EVENT_CRANE_ID_CONFLICT) return "?";
  return to_string(static_cast<EventKind>(kind));
}

namespace {
// One State member of each type.
void add(Object& o, const records::FieldInfo& f, double v) { o.num(f.name, v); }
void add(Object& o, const records::FieldInfo& f, std::uint64_t v) { o.u64(f.name, v); }
void add(Object& o, const records::FieldInfo& f, std::uint32_t v) { o.u64(f.name, v); }
void add(Object& o, const records::FieldInfo& f, bool v) { o.boolean(f.name, v); }
void add(Object& o, const records::FieldInfo& f, craned_Mode v) { o.str(f.name, mode_name(v)); }
}  // namespace

std::string to_json(const craned_State& s) {
  Object o;
  o.raw("crane_id", text(s.crane_id));
  records::for_each_dds_field(s, [&](const records::FieldInfo& f, const auto& v) { add(o, f, v); });
  return o.done();
}

std::string to_json(const craned_Event& e) {
  return Object()
      .raw("crane_id", text(e.crane_id))
      .u64("stamp_ns", e.stamp_ns)
      .u64("sequence", e.sequence)
      .str("kind", event_kind_name(e.kind))
      .str("mode_from", mode_name(e.mode_from))
      .str("mode_to", mode_name(e.mode_to))
      .num("x_m", e.x_m)
      .num("v_mps", e.v_mps)
      .num("theta_rad", e.theta_rad)
      .num("theta_dot_radps", e.theta_dot_radps)
      .num("value", e.value)
      .u64("command_sequence", e.command_sequence)
      .raw("command_sender", text(e.command_sender))
      .raw("reason", text(e.reason))
      .boolean("obstacle_present", e.obstacle_present)
      .num("obstacle_distance_m", e.obstacle_distance_m)
      .num("zone_length_m", e.zone_length_m)
      .done();
}

}  // namespace craned::dds
