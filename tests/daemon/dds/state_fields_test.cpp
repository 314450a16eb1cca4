// One definition of the cycle's record: the IDL's State has the `dds` fields
// of the field table (craned/records/cycle_fields.hpp) by name, order and
// type, and the JSON of a State sample has exactly those keys.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "craned.h"
#include "craned/dds/json.hpp"
#include "craned/dds/records.hpp"
#include "craned/records/cycle_fields.hpp"

namespace craned::dds {
namespace {

using records::FieldType;
using records::kCycleFields;

const char* idl_type(FieldType t) {
  switch (t) {
    case FieldType::kUInt64:
      return "uint64";
    case FieldType::kUInt32:
      return "uint32";
    case FieldType::kDouble:
      return "double";
    case FieldType::kBool:
      return "boolean";
    case FieldType::kMode:
      return "Mode";
  }
  return "?";
}

struct Member {
  std::string type, name;
  bool operator==(const Member& o) const { return type == o.type && name == o.name; }
};

std::ostream& operator<<(std::ostream& os, const Member& m) {
  return os << m.type << " " << m.name;
}

/// The members of `struct State` in craned.idl, in order.
std::vector<Member> idl_state_members() {
  std::ifstream in(CRANED_SOURCE_DIR "/daemon/dds/craned.idl");
  std::stringstream text;
  text << in.rdbuf();
  const std::string idl = text.str();
  const std::size_t begin = idl.find("struct State {");
  const std::size_t end = idl.find("};", begin);
  EXPECT_NE(begin, std::string::npos);
  std::istringstream body(idl.substr(begin, end - begin));
  std::vector<Member> out;
  std::string line;
  const std::regex member(
      R"(^\s*(@key\s+)?([A-Za-z_][A-Za-z0-9_<>]*)\s+([A-Za-z_][A-Za-z0-9_]*)\s*;)");
  while (std::getline(body, line)) {
    std::smatch m;
    if (std::regex_search(line, m, member)) out.push_back({m[2], m[3]});
  }
  return out;
}

std::vector<Member> table_dds_members() {
  std::vector<Member> out{{"string<31>", "crane_id"}};
  for (const auto& f : kCycleFields) {
    if (f.dds) out.push_back({idl_type(f.type), f.name});
  }
  return out;
}

TEST(StateFields, TheIdlStateMatchesTheFieldTableByNameOrderAndType) {
  const std::vector<Member> idl = idl_state_members();
  ASSERT_GT(idl.size(), 10u);
  EXPECT_EQ(idl, table_dds_members());
}

TEST(StateFields, EveryFieldHasAnSiNameAUnitWhereItNeedsOneAndADescription) {
  std::vector<std::string> names;
  for (const auto& f : kCycleFields) {
    const std::string name = f.name;
    EXPECT_FALSE(std::string(f.description).empty()) << name;
    EXPECT_THAT(names, ::testing::Not(::testing::Contains(name))) << "twice: " << name;
    names.push_back(name);
    if (f.type == FieldType::kDouble) {
      EXPECT_FALSE(std::string(f.unit).empty()) << name << ": a quantity needs its unit";
      // The unit is the name's suffix.
      static const std::vector<std::pair<std::string, std::string>> suffix = {
          {"_m", "m"}, {"_mps", "m/s"}, {"_rad", "rad"}, {"_radps", "rad/s"},
          {"_n", "N"}, {"_s", "s"},     {"_us", "us"},   {"_ms", "ms"}};
      bool matched = false;
      for (const auto& [end, unit] : suffix) {
        if (name.size() > end.size() &&
            name.compare(name.size() - end.size(), end.size(), end) == 0) {
          EXPECT_EQ(std::string(f.unit), unit) << name;
          matched = true;
        }
      }
      EXPECT_TRUE(matched) << name << ": no SI suffix";
    }
    if (f.valid_if != nullptr) {
      EXPECT_THAT(names, ::testing::Contains(std::string(f.valid_if)))
          << name << ": valid_if names a field that comes before it";
    }
  }
}

TEST(StateFields, TheJsonOfAStateSampleHasExactlyTheTablesKeysInOrder) {
  craned_State s{};
  set_text(s.crane_id, "bay-1");
  s.mode = craned_MODE_BRAKING;
  s.x_m = 1.25;
  s.predicted_reach_m = 0.75;
  s.fault_flags = 5;
  s.estimate_valid = true;
  const std::string json = to_json(s);
  std::vector<std::string> keys;
  const std::regex key(R"re("([a-z_]+)":)re");
  for (auto it = std::sregex_iterator(json.begin(), json.end(), key); it != std::sregex_iterator();
       ++it) {
    keys.push_back((*it)[1]);
  }
  std::vector<std::string> expected;
  for (const Member& m : table_dds_members()) expected.push_back(m.name);
  EXPECT_EQ(keys, expected) << json;
  EXPECT_THAT(json, ::testing::HasSubstr("\"mode\":\"BRAKING\""));
  EXPECT_THAT(json, ::testing::HasSubstr("\"predicted_reach_m\":0.75"));
  EXPECT_THAT(json, ::testing::HasSubstr("\"fault_flags\":5"));
  EXPECT_THAT(json, ::testing::HasSubstr("\"estimate_valid\":true"));
}

}  // namespace
}  // namespace craned::dds
