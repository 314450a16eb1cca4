// Strict YAML reading: every error names the file, line, key path and value.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>

#include "craned/config/config_reader.hpp"

using craned::config::ConfigError;
using craned::config::MapReader;
using craned::config::Range;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ConfigReader, ReadsValuesOfEachType) {
  auto r = MapReader::from_string("a: 1.5\nb: 7\nc: true\nd: hello\ne: [1, 2, 3]\nf: {g: 2}\n",
                                  "t.yaml");
  EXPECT_DOUBLE_EQ(r.number("a"), 1.5);
  EXPECT_EQ(r.integer("b", 0, 10), 7);
  EXPECT_TRUE(r.boolean("c"));
  EXPECT_EQ(r.string("d"), "hello");
  EXPECT_EQ(r.numbers("e", Range::any(), 1, 5), (std::vector<double>{1, 2, 3}));
  auto f = r.map("f");
  EXPECT_DOUBLE_EQ(f.number("g"), 2.0);
  EXPECT_NO_THROW(f.finish());
  EXPECT_NO_THROW(r.finish());
}

TEST(ConfigReader, MissingKeyNamesThePath) {
  auto r = MapReader::from_string("crane:\n  m: 1\n", "t.yaml");
  auto c = r.map("crane");
  const std::string msg = error_of([&] { c.number("rope_length_m"); });
  EXPECT_THAT(msg, HasSubstr("t.yaml:2"));
  EXPECT_THAT(msg, HasSubstr("crane.rope_length_m"));
  EXPECT_THAT(msg, HasSubstr("missing"));
}

TEST(ConfigReader, UnknownKeyNamesKeyAndLine) {
  auto r = MapReader::from_string("a: 1\nbogus: 2\n", "t.yaml");
  r.number("a");
  const std::string msg = error_of([&] { r.finish(); });
  EXPECT_THAT(msg, HasSubstr("t.yaml:2: bogus: unknown key"));
}

TEST(ConfigReader, DuplicateKeyIsAnError) {
  EXPECT_THAT(error_of([] { MapReader::from_string("a: 1\nb: 2\na: 3\n", "t.yaml"); }),
              HasSubstr("t.yaml:3: a: duplicate key"));
  EXPECT_THAT(error_of([] {
                auto r = MapReader::from_string("s:\n  k: 1\n  k: 2\n", "t.yaml");
                r.map("s");
              }),
              HasSubstr("t.yaml:3: s.k: duplicate key"));
}

TEST(ConfigReader, UnknownNestedKeyHasFullPath) {
  auto r = MapReader::from_string("loop:\n  period_s: 0.05\n  prio: 3\n", "t.yaml");
  auto loop = r.map("loop");
  loop.number("period_s");
  EXPECT_THAT(error_of([&] { loop.finish(); }), HasSubstr("t.yaml:3: loop.prio: unknown key"));
}

TEST(ConfigReader, WrongTypeNamesTheValue) {
  auto r = MapReader::from_string("a: fast\nb: [1]\nc: 1.5\nd: maybe\n", "t.yaml");
  EXPECT_THAT(error_of([&] { r.number("a"); }), HasSubstr("a: must be a number, got 'fast'"));
  EXPECT_THAT(error_of([&] { r.number("b"); }), HasSubstr("got a sequence"));
  EXPECT_THAT(error_of([&] { r.integer("c", 0, 9); }), HasSubstr("must be an integer, got '1.5'"));
  EXPECT_THAT(error_of([&] { r.boolean("d"); }), HasSubstr("must be true or false, got 'maybe'"));
}

TEST(ConfigReader, OutOfRangeAndNonFinite) {
  auto r = MapReader::from_string("a: -2\nb: .nan\nc: .inf\nd: 11\n", "t.yaml");
  EXPECT_THAT(error_of([&] { r.number("a", Range::positive()); }),
              HasSubstr("t.yaml:1: a: must be > 0, got -2"));
  EXPECT_THAT(error_of([&] { r.number("b"); }), HasSubstr("must be finite"));
  EXPECT_THAT(error_of([&] { r.number("c"); }), HasSubstr("must be finite"));
  EXPECT_THAT(error_of([&] { r.integer("d", 1, 10); }), HasSubstr("must be in [1, 10], got 11"));
}

TEST(ConfigReader, ChoiceListsTheAlternatives) {
  auto r = MapReader::from_string("kind: fancy\n", "t.yaml");
  EXPECT_THAT(error_of([&] {
                r.choice("kind", {"mpc", "ua"});
              }),
              HasSubstr("must be one of mpc, ua, got 'fancy'"));
}

TEST(ConfigReader, DefaultsApplyOnlyWhenAbsent) {
  auto r = MapReader::from_string("a: 3\n", "t.yaml");
  EXPECT_DOUBLE_EQ(r.number_or("a", 1.0), 3.0);
  EXPECT_DOUBLE_EQ(r.number_or("b", 1.0), 1.0);
  EXPECT_NO_THROW(r.finish());
}

TEST(ConfigReader, InvalidYamlAndMissingFile) {
  EXPECT_THAT(error_of([] { MapReader::from_string("a: [1, 2\n", "bad.yaml"); }),
              HasSubstr("bad.yaml"));
  EXPECT_THAT(error_of([] { MapReader::from_file("/nonexistent/x.yaml"); }),
              HasSubstr("cannot open"));
  EXPECT_THAT(error_of([] { MapReader::from_string("- 1\n- 2\n", "seq.yaml"); }),
              HasSubstr("must be a mapping"));
}

TEST(ConfigReader, SequenceElementErrorsNameTheIndex) {
  auto r = MapReader::from_string("q: [1, -1]\n", "t.yaml");
  EXPECT_THAT(error_of([&] { r.numbers("q", Range::non_negative(), 1, 4); }),
              HasSubstr("q: element 1 must be >= 0, got -1"));
}

// The installed template (/etc/craned of the Debian package) holds FILL-IN
// placeholders: reading it fails, naming every one by line and key path,
// wherever it sits (nested, in a sequence) and whatever follows the marker.
TEST(ConfigReader, ATemplatePlaceholderIsRefusedNamingEveryOne) {
  const std::string text =
      "crane:\n"
      "  trolley_mass_kg: FILL-IN\n"
      "  rope_length_m: 1.6\n"
      "drivers:\n"
      "  trolley_drive:\n"
      "    parameters:\n"
      "      interface: \"FILL-IN the drive's CAN interface\"\n"
      "list: [1, FILL-IN]\n";
  const std::string e = error_of([&] { MapReader::from_string(text, "/etc/craned/crane.yaml"); });
  EXPECT_THAT(e, HasSubstr("3 values are not filled in"));
  EXPECT_THAT(
      e, HasSubstr("/etc/craned/crane.yaml:2: crane.trolley_mass_kg: not filled in (FILL-IN)"));
  EXPECT_THAT(e, HasSubstr("/etc/craned/crane.yaml:7: drivers.trolley_drive.parameters.interface: "
                           "not filled in (FILL-IN the drive's CAN interface)"));
  EXPECT_THAT(e, HasSubstr("/etc/craned/crane.yaml:8: list[1]: not filled in"));
  EXPECT_THAT(e, Not(HasSubstr("rope_length_m")));
  // The marker must start the value: a value that merely contains it is data.
  EXPECT_NO_THROW(MapReader::from_string("note: not FILL-IN\n", "t.yaml"));
  EXPECT_NO_THROW(MapReader::from_string("note: fill-in\n", "t.yaml"));
}

}  // namespace
