// The `dds:` section of craned.yaml and the records' helpers.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "craned/dds/participant.hpp"
#include "craned/dds/records.hpp"
#include "craned/dds/settings.hpp"

namespace craned::dds {
namespace {

using ::testing::HasSubstr;

// Parsed as if it were config/craned.yaml, so a relative config_file is
// looked up in config/.
config::MapReader section(const std::string& yaml) {
  auto root = config::MapReader::from_string(yaml, CRANED_SOURCE_DIR "/config/craned.yaml");
  return root.map("dds");
}

TEST(DdsSettings, ReadsEveryKey) {
  auto r = section(
      "dds:\n  domain_id: 7\n  crane_id: bay-2\n  config_file: cyclonedds.xml\n"
      "  commands:\n    max_per_second: 9\n    allowed_senders: [console, plc]\n");
  const DdsSettings s = read_dds_settings(r);
  EXPECT_EQ(s.domain_id, 7u);
  EXPECT_EQ(s.crane_id, "bay-2");
  EXPECT_EQ(s.config_file, CRANED_SOURCE_DIR "/config/cyclonedds.xml");
  EXPECT_EQ(s.max_per_second, 9u);
  EXPECT_EQ(s.allowed_senders, (std::vector<std::string>{"console", "plc"}));

  const DdsBridgeConfig c = make_bridge_config(s, -1.0, 12.0);
  EXPECT_EQ(c.dds_config, "file://" CRANED_SOURCE_DIR "/config/cyclonedds.xml");
  EXPECT_EQ(c.commands.x_min_m, -1.0);
  EXPECT_EQ(c.commands.x_max_m, 12.0);
  EXPECT_EQ(c.commands.max_per_second, 9u);
}

TEST(DdsSettings, DefaultsForOptionalKeys) {
  auto r = section("dds:\n  config_file: cyclonedds.xml\n");
  const DdsSettings s = read_dds_settings(r);
  EXPECT_EQ(s.domain_id, 0u);
  EXPECT_EQ(s.crane_id, kDefaultCraneId);
  EXPECT_EQ(s.max_per_second, 5u);
  EXPECT_TRUE(s.allowed_senders.empty());
}

TEST(DdsSettings, ErrorsNameTheKeyAndValue) {
  const auto error_of = [](const std::string& yaml) -> std::string {
    try {
      auto r = section(yaml);
      read_dds_settings(r);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_THAT(error_of("dds:\n  domain_id: 300\n  config_file: cyclonedds.xml\n"),
              HasSubstr("domain_id"));
  EXPECT_THAT(error_of("dds:\n  crane_id: 'a b'\n  config_file: cyclonedds.xml\n"),
              HasSubstr("crane_id"));
  EXPECT_THAT(error_of("dds:\n  config_file: nowhere.xml\n"), HasSubstr("nowhere.xml"));
  EXPECT_THAT(error_of("dds:\n  config_file: cyclonedds.xml\n  colour: red\n"),
              HasSubstr("colour"));
  EXPECT_THAT(error_of("dds:\n  config_file: cyclonedds.xml\n  commands:\n"
                       "    allowed_senders: ['']\n"),
              HasSubstr("allowed_senders"));
  EXPECT_THAT(error_of("dds:\n  config_file: cyclonedds.xml\n  commands:\n"
                       "    max_per_second: 0\n"),
              HasSubstr("max_per_second"));
}

// Any existing file stands in for the PEM/S-MIME files: the settings only
// resolve and check the paths (the participant checks the content).
const char* kSecurity =
    "  security:\n    identity_ca: cyclonedds.xml\n    permissions_ca: cyclonedds.xml\n"
    "    governance: cyclonedds.xml\n    certificate: crane.yaml\n"
    "    private_key: cyclonedds.xml\n    permissions: cyclonedds.xml\n";

TEST(DdsSettings, SecurityPathsAreRelativeToTheConfigFile) {
  auto r = section(std::string("dds:\n  config_file: cyclonedds.xml\n  commands:\n"
                               "    max_senders: 8\n    sequence_window: 1000\n") +
                   kSecurity);
  const DdsSettings s = read_dds_settings(r);
  ASSERT_TRUE(s.security.has_value());
  EXPECT_EQ(s.security->certificate, CRANED_SOURCE_DIR "/config/crane.yaml");
  EXPECT_EQ(s.security->identity_ca, CRANED_SOURCE_DIR "/config/cyclonedds.xml");
  EXPECT_TRUE(s.security->crl.empty());
  EXPECT_EQ(s.security->plugin_dir, default_security_plugin_dir());
  const DdsBridgeConfig c = make_bridge_config(s, 0.0, 1.0);
  ASSERT_TRUE(c.security.has_value());
  EXPECT_EQ(c.commands.max_senders, 8u);
  EXPECT_EQ(c.commands.sequence_window, 1000u);
}

TEST(DdsSettings, NoSecuritySectionMeansAnOpenDomain) {
  auto r = section("dds:\n  config_file: cyclonedds.xml\n");
  EXPECT_FALSE(read_dds_settings(r).security.has_value());
}

TEST(DdsSettings, SecurityErrorsNameTheKeyAndTheFile) {
  const auto error_of = [](const std::string& yaml) -> std::string {
    try {
      auto r = section(yaml);
      read_dds_settings(r);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  std::string missing = std::string("dds:\n  config_file: cyclonedds.xml\n") + kSecurity;
  missing.replace(missing.find("certificate: crane.yaml"), 23, "certificate: nope.pem");
  EXPECT_THAT(error_of(missing), HasSubstr("certificate"));
  EXPECT_THAT(error_of(missing), HasSubstr("nope.pem\": no such file"));
  EXPECT_THAT(error_of("dds:\n  config_file: cyclonedds.xml\n  security:\n"
                       "    identity_ca: cyclonedds.xml\n"),
              HasSubstr("permissions_ca"));
  EXPECT_THAT(error_of(std::string("dds:\n  config_file: cyclonedds.xml\n") + kSecurity +
                       "    colour: red\n"),
              HasSubstr("colour"));
  EXPECT_THAT(error_of(std::string("dds:\n  config_file: cyclonedds.xml\n") + kSecurity +
                       "    plugin_dir: /nowhere\n"),
              HasSubstr("plugin_dir"));
}

TEST(Ids, SanitizedKeepsPrintableTextAndEscapesTheRest) {
  EXPECT_EQ(sanitized("crane-cmd@host"), "crane-cmd@host");
  EXPECT_EQ(sanitized("a\nb\x1b[2Jc\\"), "a\\x0ab\\x1b[2Jc\\x5c");
  EXPECT_EQ(sanitized(std::string(100, 'x'), 10), std::string(10, 'x') + "...");
  EXPECT_EQ(sanitized("\xc3\xa9"), "\\xc3\\xa9");
}

TEST(Ids, PartitionsNameTheCraneAndTheSender) {
  EXPECT_EQ(crane_partition("crane-1"), "craned/crane-1");
  EXPECT_EQ(sender_partition("crane-1", "alice"), "craned/crane-1/alice");
  EXPECT_EQ(senders_of_partition("crane-1"), "craned/crane-1/*");
  EXPECT_EQ(sender_of_partition("craned/crane-1/alice", "crane-1"), "alice");
  EXPECT_EQ(sender_of_partition("craned/crane-1.x/alice", "crane-1"), "");
  EXPECT_EQ(sender_of_partition("craned/crane-1/", "crane-1"), "");
  EXPECT_EQ(sender_of_partition("craned/crane-1/a/b", "crane-1"), "");  // '/' is no id char
  EXPECT_EQ(sender_of_partition("craned/crane-1/al\nice", "crane-1"), "");
}

TEST(Records, SetTextTruncatesAndTerminates) {
  char buf[4];
  set_text(buf, "abcdef");
  EXPECT_STREQ(buf, "abc");
  set_text(buf, "");
  EXPECT_STREQ(buf, "");
}

TEST(Records, MakeEventCopiesTheState) {
  StateRecord s;
  s.x_m = 1.5;
  s.v_mps = -0.2;
  s.theta_rad = 0.01;
  s.theta_dot_radps = 0.03;
  const EventRecord e = make_event(EventKind::kModeChange, 42, Mode::kMoving, Mode::kBraking, s,
                                   2.5, "obstacle at 2.5 m");
  EXPECT_EQ(e.kind, EventKind::kModeChange);
  EXPECT_EQ(e.stamp_ns, 42u);
  EXPECT_EQ(e.mode_from, Mode::kMoving);
  EXPECT_EQ(e.mode_to, Mode::kBraking);
  EXPECT_EQ(e.x_m, 1.5);
  EXPECT_EQ(e.v_mps, -0.2);
  EXPECT_EQ(e.theta_rad, 0.01);
  EXPECT_EQ(e.theta_dot_radps, 0.03);
  EXPECT_EQ(e.value, 2.5);
  EXPECT_STREQ(e.reason, "obstacle at 2.5 m");
  EXPECT_STREQ(to_string(e.kind), "MODE_CHANGE");
  EXPECT_STREQ(to_string(Mode::kHolding), "HOLDING");
  EXPECT_STREQ(to_string(CommandKind::kEstop), "ESTOP");
}

TEST(Ids, ValidAndInvalid) {
  EXPECT_EQ(id_problem("crane-1"), "");
  EXPECT_EQ(id_problem("crane-cmd@host.local:1"), "");
  EXPECT_EQ(id_problem(""), "must not be empty");
  EXPECT_EQ(id_problem(std::string(32, 'a')), "longer than 31 characters");
  EXPECT_NE(id_problem("a b"), "");
}

}  // namespace
}  // namespace craned::dds
