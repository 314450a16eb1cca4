// The one JSON form (craned_json): numbers read back to the same double,
// non-finite values are null, every string is escaped.
#include "craned/json/json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

namespace craned::json {
namespace {

TEST(Json, NumbersReadBackToTheSameDouble) {
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<std::uint64_t> bits;
  int checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t b = bits(rng);
    double v;
    std::memcpy(&v, &b, sizeof v);
    if (!std::isfinite(v)) continue;
    const std::string text = dump(Json(v));
    const double back = Json::parse(text).get<double>();
    ASSERT_EQ(back, v) << text;
    ++checked;
  }
  EXPECT_GT(checked, 19000);
  for (const double v : {0.1, 1.0 / 3.0, 0.30036712345678901, 5e-324, 1e300, -0.0, 10.0}) {
    EXPECT_EQ(Json::parse(dump(Json(v))).get<double>(), v) << dump(Json(v));
  }
  EXPECT_EQ(dump(Json(10.0)), "10.0") << "a double stays a double";
  EXPECT_EQ(dump(Json(std::uint64_t{301})), "301");
}

TEST(Json, NonFiniteValuesAreNull) {
  Json j;
  j["nan"] = number(std::nan(""));
  j["inf"] = number(std::numeric_limits<double>::infinity());
  j["minus_inf"] = number(-std::numeric_limits<double>::infinity());
  j["raw_nan"] = std::nan("");  // even without number()
  j["x"] = number(0.25);
  EXPECT_EQ(dump(j),
            R"({"nan": null, "inf": null, "minus_inf": null, "raw_nan": null, "x": 0.25})");
  EXPECT_EQ(dump_compact(j), R"({"nan":null,"inf":null,"minus_inf":null,"raw_nan":null,"x":0.25})");
}

TEST(Json, EveryStringIsEscaped) {
  Json j;
  j["name"] = std::string("a \"quoted\" \\ name\n\twith\x01 control");
  j["bad utf-8"] = std::string("caf\xc3");  // truncated sequence: replaced, not thrown
  const std::string text = dump(j);
  EXPECT_EQ(text.find('\n'), std::string::npos) << "one line";
  const Json back = Json::parse(text);
  EXPECT_EQ(back["name"].get<std::string>(), "a \"quoted\" \\ name\n\twith\x01 control");
  EXPECT_EQ(back["bad utf-8"].get<std::string>(), "caf\xef\xbf\xbd");
}

TEST(Json, DumpKeepsTheKeysOrderAndNests) {
  Json j;
  j["b"] = 1;
  j["a"] = Json::array({1.5, true, nullptr});
  j["c"]["d"] = "e";
  EXPECT_EQ(dump(j), R"({"b": 1, "a": [1.5, true, null], "c": {"d": "e"}})");
  EXPECT_EQ(dump_compact(j), R"({"b":1,"a":[1.5,true,null],"c":{"d":"e"}})");
}

}  // namespace
}  // namespace craned::json
