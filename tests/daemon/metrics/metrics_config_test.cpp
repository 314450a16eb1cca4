// The metrics: section of craned.yaml: optional (off when absent), strict
// (unknown keys, a missing enabled), and a listen address that is not
// IPv4:port or whose port is out of range is an error naming
// metrics.listen and the value. The shipped configurations carry it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "craned/daemon/daemon_config.hpp"
#include "test_config.hpp"

namespace craned::daemon {
namespace {

using testing::ConfigFixture;
using ::testing::HasSubstr;

std::string error_of(ConfigFixture& f) {
  const std::string file = f.write();
  try {
    load_daemon_config(file);
  } catch (const config::ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(file + ":"));
    EXPECT_GT(e.line(), 0) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no ConfigError";
  return {};
}

TEST(MetricsConfig, AbsentIsOffAndAValidSectionIsRead) {
  ConfigFixture f;
  f.root().remove("metrics");
  EXPECT_FALSE(f.load().metrics.enabled);
  f.root()["metrics"]["enabled"] = true;
  f.root()["metrics"]["listen"] = "127.0.0.1:19464";
  const MetricsConfig m = f.load().metrics;
  EXPECT_TRUE(m.enabled);
  EXPECT_EQ(m.host, "127.0.0.1");
  EXPECT_EQ(m.port, 19464);
  EXPECT_TRUE(m.loopback());
  f.root()["metrics"]["listen"] = "0.0.0.0:65535";
  EXPECT_FALSE(f.load().metrics.loopback());
  EXPECT_EQ(f.load().metrics.port, 65535);
  f.root()["metrics"].remove("listen");
  EXPECT_EQ(f.load().metrics.listen, MetricsConfig::kDefaultListen);
  EXPECT_EQ(f.load().metrics.port, 9464);
}

TEST(MetricsConfig, ABadListenAddressNamesTheFieldAndTheValue) {
  struct Case {
    const char* listen;
    const char* expect;
  };
  for (const Case c : {Case{"localhost:9464", "must be an IPv4 address"},
                       Case{"[::1]:9464", "must be an IPv4 address"},
                       Case{"127.0.0.1", "must be HOST:PORT"}, Case{"9464", "must be HOST:PORT"},
                       Case{"127.0.0.1:", "must be a decimal number in [1, 65535]"},
                       Case{"127.0.0.1:http", "must be a decimal number in [1, 65535]"},
                       Case{"127.0.0.1:-1", "must be a decimal number in [1, 65535]"},
                       Case{"127.0.0.1:0", "out of range [1, 65535]"},
                       Case{"127.0.0.1:65536", "out of range [1, 65535]"},
                       Case{"127.0.0.1:99999", "out of range [1, 65535]"},
                       Case{"127.0.0.1:1234567", "must be a decimal number in [1, 65535]"},
                       Case{"300.0.0.1:9464", "must be an IPv4 address"},
                       Case{":9464", "must be an IPv4 address"}}) {
    SCOPED_TRACE(c.listen);
    ConfigFixture f;
    f.root()["metrics"]["enabled"] = true;
    f.root()["metrics"]["listen"] = c.listen;
    const std::string what = error_of(f);
    EXPECT_THAT(what, HasSubstr("metrics.listen"));
    EXPECT_THAT(what, HasSubstr(std::string("'") + c.listen + "'"));
    EXPECT_THAT(what, HasSubstr(c.expect));
  }
}

TEST(MetricsConfig, TheSectionIsStrict) {
  ConfigFixture f;
  f.root()["metrics"] = YAML::Node(YAML::NodeType::Map);
  f.root()["metrics"]["listen"] = "127.0.0.1:9464";
  EXPECT_THAT(error_of(f), HasSubstr("metrics.enabled"));
  f.root()["metrics"]["enabled"] = "sometimes";
  EXPECT_THAT(error_of(f), HasSubstr("metrics.enabled"));
  f.root()["metrics"]["enabled"] = true;
  f.root()["metrics"]["port"] = 9464;
  EXPECT_THAT(error_of(f), HasSubstr("metrics.port: unknown key"));
}

// config/craned.yaml (the simulated demo, and every test's base) ships it
// off; the hardware configuration and the installed template on loopback.
TEST(MetricsConfig, TheShippedConfigurationsCarryTheSection) {
  ConfigFixture f;
  EXPECT_FALSE(f.load().metrics.enabled) << "config/craned.yaml";
  for (const char* file : {"config/craned-hw.yaml", "config/template/craned.yaml"}) {
    std::ifstream in(testing::source_path(file));
    std::stringstream text;
    text << in.rdbuf();
    const YAML::Node root = YAML::Load(text.str());
    ASSERT_TRUE(root["metrics"]) << file;
    EXPECT_TRUE(root["metrics"]["enabled"].as<bool>()) << file;
    std::string host;
    int port = 0;
    EXPECT_EQ(parse_listen_address(root["metrics"]["listen"].as<std::string>(), host, port), "")
        << file;
    EXPECT_EQ(host, "127.0.0.1") << file << ": on loopback";
  }
}

}  // namespace
}  // namespace craned::daemon
