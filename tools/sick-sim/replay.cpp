#include "replay.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "craned/json/json.hpp"
#include "craned/record/mcap.hpp"
#include "craned/record/schema.hpp"

namespace craned::sicksim {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr int kMaxBeams = 1441;  // RangeScan::kMaxBeams, the driver's limit

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::runtime_error(field + ": " + why);
}

std::string text_of(const json::Json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

double finite_number(const json::Json& msg, const char* field) {
  if (!msg.contains(field)) bad(field, "missing");
  const json::Json& v = msg.at(field);
  if (!v.is_number()) bad(field, "= " + text_of(v) + ": must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) bad(field, "= " + text_of(v) + ": must be finite");
  return d;
}

}  // namespace

std::uint32_t range_to_mm(double r) {
  if (std::isnan(r) || std::isinf(r) || r == 0.0) return 0;
  if (r < 0.0) throw std::runtime_error("range " + std::to_string(r) + " m is negative");
  const double mm = std::round(r * 1000.0);
  if (mm > 65535.0) {
    throw std::runtime_error("range " + std::to_string(r) +
                             " m is beyond the telegram's 16-bit mm channel (65.535 m)");
  }
  return mm < 1.0 ? 1u : static_cast<std::uint32_t>(mm);
}

ReplayScan parse_laser_scan(std::string_view text) {
  json::Json msg;
  try {
    msg = json::Json::parse(text.begin(), text.end());
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("not JSON: ") + e.what());
  }
  if (!msg.is_object()) bad("message", "= " + text_of(msg) + ": must be an object");
  ReplayScan scan;
  const double start = finite_number(msg, "start_angle");
  const double end = finite_number(msg, "end_angle");
  if (!msg.contains("ranges") || !msg.at("ranges").is_array()) {
    bad("ranges", msg.contains("ranges") ? "= " + text_of(msg.at("ranges")) + ": must be an array"
                                         : "missing");
  }
  const json::Json& ranges = msg.at("ranges");
  if (ranges.size() < 2 || ranges.size() > static_cast<std::size_t>(kMaxBeams)) {
    bad("ranges", "has " + std::to_string(ranges.size()) + " values: must have 2.." +
                      std::to_string(kMaxBeams));
  }
  scan.ranges_mm.reserve(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const json::Json& v = ranges[i];
    double r = 0.0;
    if (v.is_number()) {
      r = v.get<double>();
    } else if (v.is_null() ||
               (v.is_string() && (v == "NaN" || v == "Infinity" || v == "-Infinity"))) {
      r = std::nan("");
    } else {
      bad("ranges[" + std::to_string(i) + "]",
          "= " + text_of(v) + ": must be a number, \"NaN\", \"Infinity\" or null");
    }
    try {
      scan.ranges_mm.push_back(range_to_mm(r));
    } catch (const std::runtime_error& e) {
      bad("ranges[" + std::to_string(i) + "]", e.what());
    }
  }
  const double step_deg = (end - start) * kRadToDeg / static_cast<double>(ranges.size() - 1);
  const long step_e4 = std::lround(step_deg * 1e4);
  if (!(step_e4 >= 1)) {
    bad("end_angle", "= " + std::to_string(end) + " with start_angle " + std::to_string(start) +
                         ": the beams must go counterclockwise by at least 0.0001 deg");
  }
  const double start_e4 = std::round((start * kRadToDeg + 90.0) * 1e4);
  if (std::abs(start_e4) > 3.6e6 * 2) {
    bad("start_angle", "= " + std::to_string(start) + ": beyond two turns");
  }
  scan.geometry.start_angle_e4 = static_cast<std::int32_t>(start_e4);
  scan.geometry.step_e4 = static_cast<std::uint32_t>(step_e4);
  return scan;
}

Replay load_replay(const std::string& path, const std::string& topic) {
  const auto fail = [&](const std::string& why) {
    throw std::runtime_error("--replay " + path + ": " + why);
  };
  std::optional<record::mcap::McapReader> reader;
  try {
    reader.emplace(record::mcap::McapReader::open(path));
  } catch (const std::exception& e) {
    fail(e.what());
  }
  std::vector<const record::mcap::Channel*> scans;
  std::string all;
  for (const auto& [id, ch] : reader->channels()) {
    const auto schema = reader->schemas().find(ch.schema_id);
    const bool is_scan =
        schema != reader->schemas().end() && schema->second.name == record::kLaserScanSchemaName;
    if (is_scan) {
      scans.push_back(&ch);
      all += (all.empty() ? "" : ", ") + ch.topic;
    }
  }
  const record::mcap::Channel* chosen = nullptr;
  if (topic.empty()) {
    if (scans.empty()) fail("no channel with schema foxglove.LaserScan");
    if (scans.size() > 1) {
      fail("several foxglove.LaserScan channels (" + all + "): pick one with --replay-topic");
    }
    chosen = scans.front();
  } else {
    for (const auto* ch : scans) {
      if (ch->topic == topic) chosen = ch;
    }
    if (chosen == nullptr) {
      fail("no foxglove.LaserScan channel on topic '" + topic +
           "' (there are: " + (all.empty() ? "none" : all) + ")");
    }
  }
  if (chosen->message_encoding != "json") {
    fail("topic '" + chosen->topic + "': message encoding '" + chosen->message_encoding +
         "', only json is read");
  }
  Replay out;
  out.topic = chosen->topic;
  std::size_t index = 0;
  try {
    reader->for_each_message([&](const record::mcap::MessageView& m) {
      if (m.channel->id != chosen->id) return;
      ++index;
      try {
        ReplayScan s = parse_laser_scan(
            std::string_view(reinterpret_cast<const char*>(m.data.data()), m.data.size()));
        s.log_time_ns = m.log_time;
        out.scans.push_back(std::move(s));
      } catch (const std::runtime_error& e) {
        throw std::runtime_error("topic '" + chosen->topic + "', message " + std::to_string(index) +
                                 " (log time " + std::to_string(m.log_time) + " ns): " + e.what());
      }
    });
  } catch (const std::exception& e) {
    fail(e.what());
  }
  if (out.scans.empty()) fail("topic '" + chosen->topic + "' has no messages");
  std::stable_sort(
      out.scans.begin(), out.scans.end(),
      [](const ReplayScan& a, const ReplayScan& b) { return a.log_time_ns < b.log_time_ns; });
  // The telegram's scan frequency field: the recording's mean rate.
  const double span_s =
      1e-9 * static_cast<double>(out.scans.back().log_time_ns - out.scans.front().log_time_ns);
  const double hz = out.scans.size() > 1 && span_s > 0
                        ? static_cast<double>(out.scans.size() - 1) / span_s
                        : 25.0;
  for (auto& s : out.scans) s.geometry.frequency_hz = std::clamp(hz, 0.01, 1000.0);
  return out;
}

}  // namespace craned::sicksim
