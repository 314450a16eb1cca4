// JsonWriter (numbers that read back bit for bit, the non-finite form,
// escaping) and the channel schemas (valid JSON Schema that Foxglove's
// JSON Schema reader accepts, the foxglove.LaserScan shape).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "craned/record/json_writer.hpp"
#include "craned/record/schema.hpp"

namespace craned::record {
namespace {

using nlohmann::json;

/// Reads back what JsonWriter wrote for a double: a number, or the
/// non-finite strings.
double read_double(const json& v) {
  if (v.is_string()) {
    const auto d = parse_json_number(v.get<std::string>());
    EXPECT_TRUE(d.has_value()) << v;
    return d.value_or(0.0);
  }
  return v.get<double>();
}

TEST(JsonWriter, DoublesReadBackBitForBit) {
  std::mt19937_64 rng(11);
  std::vector<double> values = {0.0,
                                -0.0,
                                1.0,
                                -1.0,
                                0.1,
                                1.0 / 3.0,
                                1e-310,
                                5e-324,
                                1.7976931348623157e308,
                                -2.2250738585072014e-308,
                                123456789012345678.0,
                                0.05,
                                9.80665};
  for (int i = 0; i < 20000; ++i) {
    const double d = std::bit_cast<double>(rng());
    if (std::isfinite(d)) values.push_back(d);
  }
  std::string out;
  JsonWriter w(out);
  w.begin_array();
  for (const double d : values) w.value(d);
  w.end_array();
  const json parsed = json::parse(out);
  ASSERT_EQ(parsed.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double back = read_double(parsed[i]);
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(values[i]))
        << "wrote " << values[i];
    // strtod agrees with nlohmann and from_chars.
  }
  // And through strtod, token by token.
  std::size_t pos = 1;
  for (const double d : values) {
    char* end = nullptr;
    const double back = std::strtod(out.c_str() + pos, &end);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(d));
    pos = static_cast<std::size_t>(end - out.c_str()) + 1;
  }
}

TEST(JsonWriter, FloatsReadBackToTheSameFloat) {
  std::mt19937 rng(5);
  std::string out;
  JsonWriter w(out);
  std::vector<float> values{0.1f, 12.5f, 3.4028235e38f, 1e-45f};
  for (int i = 0; i < 20000; ++i) {
    const float f = std::bit_cast<float>(static_cast<std::uint32_t>(rng()));
    if (std::isfinite(f)) values.push_back(f);
  }
  w.begin_array();
  for (const float f : values) w.value(f);
  w.end_array();
  std::size_t pos = 1;
  for (const float f : values) {
    char* end = nullptr;
    const float back = std::strtof(out.c_str() + pos, &end);
    ASSERT_EQ(std::bit_cast<std::uint32_t>(back), std::bit_cast<std::uint32_t>(f));
    pos = static_cast<std::size_t>(end - out.c_str()) + 1;
  }
  EXPECT_EQ(json::parse(out).size(), values.size());
}

TEST(JsonWriter, NonFiniteValuesAreStringsThatReadBack) {
  std::string out;
  JsonWriter w(out);
  const double inf = std::numeric_limits<double>::infinity();
  w.begin_object()
      .field("nan", std::nan(""))
      .field("inf", inf)
      .field("minus_inf", -inf)
      .field("fnan", std::numeric_limits<float>::quiet_NaN())
      .field("minus_zero", -0.0)
      .end_object();
  EXPECT_EQ(out,
            "{\"nan\":\"NaN\",\"inf\":\"Infinity\",\"minus_inf\":\"-Infinity\",\"fnan\":\"NaN\","
            "\"minus_zero\":-0.0}");
  const json j = json::parse(out);
  EXPECT_TRUE(std::isnan(read_double(j["nan"])));
  EXPECT_EQ(read_double(j["inf"]), inf);
  EXPECT_EQ(read_double(j["minus_inf"]), -inf);
  EXPECT_TRUE(std::signbit(read_double(j["minus_zero"])));
  EXPECT_FALSE(parse_json_number("nan?").has_value());
  EXPECT_FALSE(parse_json_number("").has_value());
  EXPECT_EQ(parse_json_number("-1.5e3"), -1500.0);
}

TEST(JsonWriter, IntegersStringsAndNesting) {
  std::string out;
  JsonWriter w(out);
  w.begin_object()
      .field("i64", std::numeric_limits<std::int64_t>::min())
      .field("u64", std::numeric_limits<std::uint64_t>::max())
      .field("flag", true)
      .field("text", std::string_view("a\"b\\c\n\x01\xc3\xa9"))
      .key("nested")
      .begin_array()
      .begin_object()
      .end_object()
      .begin_array()
      .end_array()
      .null()
      .end_array()
      .end_object();
  EXPECT_EQ(w.depth(), 0);
  const json j = json::parse(out);
  EXPECT_EQ(j["i64"].get<std::int64_t>(), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(j["u64"].get<std::uint64_t>(), std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(j["text"].get<std::string>(), "a\"b\\c\n\x01\xc3\xa9");
  EXPECT_EQ(j["nested"].dump(), "[{},[],null]");
  std::string bad;
  JsonWriter b(bad);
  EXPECT_THROW(b.end_object(), std::logic_error);
}

// The rules of Foxglove's JSON Schema reader (@foxglove/mcap-support
// parseJsonSchema): objects have "type": "object" and properties; every
// property's "type" is one of its words; array items likewise.
void expect_foxglove_readable(const json& schema, const std::string& path) {
  ASSERT_EQ(schema.value("type", ""), "object") << path;
  ASSERT_TRUE(schema.contains("properties")) << path;
  for (const auto& [name, field] : schema["properties"].items()) {
    const std::string p = path + "." + name;
    ASSERT_TRUE(field.contains("type") && field["type"].is_string()) << p;
    const std::string type = field["type"];
    if (type == "object") {
      expect_foxglove_readable(field, p);
    } else if (type == "array") {
      const std::string item = field["items"].value("type", "");
      EXPECT_TRUE(item == "number" || item == "integer" || item == "boolean" || item == "string" ||
                  item == "object")
          << p;
    } else {
      EXPECT_TRUE(type == "number" || type == "integer" || type == "boolean" || type == "string")
          << p << " " << type;
    }
  }
}

TEST(Schemas, ObjectSchemaFromAFieldTable) {
  const JsonField fields[] = {{"stamp", JsonType::kTime, "sample time"},
                              {"x_m", JsonType::kNumber, "trolley position, m"},
                              {"mode", JsonType::kString, "loop mode"},
                              {"cycle", JsonType::kInteger, "cycle count"},
                              {"valid", JsonType::kBoolean, ""},
                              {"forces_n", JsonType::kNumberArray, "planned forces, N"}};
  const json s = json::parse(json_object_schema("craned.Test", fields, "a test record"));
  expect_foxglove_readable(s, "craned.Test");
  EXPECT_EQ(s["title"], "craned.Test");
  EXPECT_EQ(s["properties"]["x_m"]["description"], "trolley position, m");
  EXPECT_EQ(s["properties"]["stamp"]["properties"]["nsec"]["maximum"], 999999999);
  EXPECT_EQ(s["required"].size(), 6u);
  EXPECT_NE(s["$comment"].get<std::string>().find("NaN"), std::string::npos);
  const JsonField dup[] = {{"a", JsonType::kNumber, ""}, {"a", JsonType::kNumber, ""}};
  EXPECT_THROW(json_object_schema("x", dup), std::invalid_argument);
}

TEST(Schemas, WriteTimeSplitsSecondsAndNanoseconds) {
  std::string out;
  JsonWriter w(out);
  w.begin_array();
  write_time(w, 1'700'000'000'123'456'789);
  write_time(w, -1);
  w.end_array();
  EXPECT_EQ(out, "[{\"sec\":1700000000,\"nsec\":123456789},{\"sec\":-1,\"nsec\":999999999}]");
}

TEST(Schemas, LaserScanHasFoxglovesShape) {
  const json s = json::parse(laser_scan_json_schema());
  expect_foxglove_readable(s, "foxglove.LaserScan");
  EXPECT_EQ(s["title"], "foxglove.LaserScan");
  EXPECT_EQ(kLaserScanSchemaName, "foxglove.LaserScan");
  const std::vector<std::string> want = {"timestamp", "frame_id", "pose",       "start_angle",
                                         "end_angle", "ranges",   "intensities"};
  EXPECT_EQ(s["required"].get<std::vector<std::string>>(), want);
  EXPECT_EQ(s["properties"]["timestamp"]["title"], "time");
  EXPECT_EQ(s["properties"]["pose"]["properties"]["orientation"]["required"].size(), 4u);
  EXPECT_EQ(s["properties"]["ranges"]["items"]["type"], "number");

  const float ranges[] = {1.5f, std::nanf(""), 3.25f};
  const float intensities[] = {10.f, 0.f, 30.f};
  LaserScanView scan;
  scan.timestamp_ns = 2'500'000'000;
  scan.frame_id = "scanner_front";
  scan.pose = planar_pose(0.5, -0.25, M_PI / 2);
  scan.start_angle_rad = -0.1;
  scan.end_angle_rad = 0.1;
  scan.ranges_m = ranges;
  scan.intensities = intensities;
  std::string out;
  JsonWriter w(out);
  write_laser_scan(w, scan);
  const json m = json::parse(out);
  for (const std::string& key : want) EXPECT_TRUE(m.contains(key)) << key;
  EXPECT_EQ(m["timestamp"]["sec"], 2);
  EXPECT_EQ(m["timestamp"]["nsec"], 500000000);
  EXPECT_EQ(m["frame_id"], "scanner_front");
  EXPECT_DOUBLE_EQ(m["pose"]["position"]["x"].get<double>(), 0.5);
  EXPECT_NEAR(m["pose"]["orientation"]["z"].get<double>(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(m["pose"]["orientation"]["w"].get<double>(), std::sqrt(0.5), 1e-15);
  EXPECT_EQ(m["ranges"][0].get<double>(), 1.5);
  EXPECT_EQ(m["ranges"][1], "NaN");
  EXPECT_EQ(m["intensities"].size(), 3u);
}

}  // namespace
}  // namespace craned::record
