#include "craned/json/json.hpp"

#include <cmath>

namespace craned::json {
namespace {

constexpr auto kReplace = Json::error_handler_t::replace;

void write_spaced(std::string& out, const Json& j) {
  if (j.is_object()) {
    out += '{';
    bool first = true;
    for (const auto& [key, value] : j.items()) {
      if (!first) out += ", ";
      first = false;
      out += Json(key).dump(-1, ' ', false, kReplace);
      out += ": ";
      write_spaced(out, value);
    }
    out += '}';
  } else if (j.is_array()) {
    out += '[';
    bool first = true;
    for (const Json& value : j) {
      if (!first) out += ", ";
      first = false;
      write_spaced(out, value);
    }
    out += ']';
  } else {
    // Scalars: nlohmann's own text (round-trip doubles, null for NaN/inf,
    // escaped strings).
    out += j.dump(-1, ' ', false, kReplace);
  }
}

}  // namespace

Json number(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

std::string dump(const Json& j) {
  std::string out;
  write_spaced(out, j);
  return out;
}

std::string dump_compact(const Json& j) {
  return j.dump(-1, ' ', false, kReplace);
}

}  // namespace craned::json
