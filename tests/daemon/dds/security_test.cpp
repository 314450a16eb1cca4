// DDS Security end to end: a DdsBridge that runs with its craned
// certificate in this process (a small thread plays the loop), and the
// attackers of issue 12 as other processes (Cyclone 0.10 gives all secure
// participants of one process the first one's permissions, so every identity
// runs in a process of its own): crane-cmd, crane-monitor and dds-rogue.
//
// Every key, certificate and signed document is made at test time by
// tools/craned-pki in a temporary folder (no keys in the repository). Each
// TEST has its own DDS domain (107..114). A negative test waits a bounded
// time (the security handshake takes ~0.3 s on loopback) and checks that
// nothing arrived while the legitimate samples did: it fails when security
// lets anything through.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds_test_support.hpp"

namespace craned::dds {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace std::chrono_literals;

const std::string kBin = CRANED_BINARY_DIR "/bin/";
const std::string kPkiTool = CRANED_SOURCE_DIR "/tools/craned-pki";
const std::string kConfig = CRANED_SOURCE_DIR "/config/cyclonedds.xml";
constexpr const char* kCrane = "sec-crane";

using testing::FakeDaemon;
using testing::Result;

Result run(const std::string& command) {
  return testing::run(command + " 2>&1");
}

// Our CAs and identities, and an attacker's CA with its own "operator".
class Pki {
 public:
  Pki() {
    char tmpl[] = "/tmp/craned-pki-test-XXXXXX";
    dir_ = mkdtemp(tmpl);
    const std::string ours = dir_ + "/ours", theirs = dir_ + "/theirs";
    ok_ = run(kPkiTool + " init " + ours).exit_code == 0 &&
          run(kPkiTool + " daemon " + ours + " " + kCrane).exit_code == 0 &&
          run(kPkiTool + " daemon " + ours + " other-crane").exit_code == 0 &&
          run(kPkiTool + " operator " + ours + " alice " + kCrane).exit_code == 0 &&
          run(kPkiTool + " operator " + ours + " bob other-crane").exit_code == 0 &&
          run(kPkiTool + " monitor " + ours + " watcher").exit_code == 0 &&
          run(kPkiTool + " init " + theirs).exit_code == 0 &&
          run(kPkiTool + " operator " + theirs + " alice " + kCrane).exit_code == 0;
  }
  ~Pki() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  bool ok() const { return ok_; }
  std::string identity(const std::string& name) const { return dir_ + "/ours/" + name; }
  std::string foreign(const std::string& name) const { return dir_ + "/theirs/" + name; }
  std::string root() const { return dir_; }

 private:
  std::string dir_;
  bool ok_ = false;
};

std::string tool_args(std::uint32_t domain) {
  return " --domain " + std::to_string(domain) + " --crane-id " + kCrane + " --dds-config " +
         kConfig;
}

// craned's DDS side with its own certificate, plus the stand-in loop.
class SecureDaemon : public FakeDaemon {
 public:
  SecureDaemon(std::uint32_t domain, const Pki& pki) : FakeDaemon(config(domain, pki)) {}

 private:
  static DdsBridgeConfig config(std::uint32_t domain, const Pki& pki) {
    DdsBridgeConfig c = testing::test_bridge_config(domain, kCrane);
    c.security = security_files_in(pki.identity(std::string("craned.") + kCrane), "test");
    return c;
  }
};

// The lines crane-monitor --json prints in `seconds` (as `identity`).
std::vector<std::string> monitor_lines(std::uint32_t domain, const std::string& identity,
                                       double seconds) {
  const Result r = run("timeout -s INT " + std::to_string(seconds) + " " + kBin + "crane-monitor" +
                       tool_args(domain) + " --json --security " + identity);
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < r.out.size()) {
    const std::size_t end = r.out.find('\n', start);
    lines.push_back(r.out.substr(start, end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return lines;
}

int count_containing(const std::vector<std::string>& lines, const std::string& what) {
  int n = 0;
  for (const auto& l : lines) n += l.find(what) != std::string::npos;
  return n;
}

bool from(const std::vector<CommandRecord>& commands, const std::string& sender) {
  for (const auto& c : commands) {
    if (sender == c.sender) return true;
  }
  return false;
}

// A rogue that publishes state (x = 200) and commands for `seconds`, while
// crane-monitor (as the monitor identity) watches: the monitor's lines.
std::vector<std::string> rogue_while_monitoring(std::uint32_t domain, const Pki& pki,
                                                const std::string& rogue_args,
                                                Result* rogue_result = nullptr) {
  Result rogue;
  std::thread t([&] {
    rogue = run(kBin + "dds-rogue --domain " + std::to_string(domain) + " --crane-id " + kCrane +
                " --seconds 6 " + rogue_args);
  });
  std::this_thread::sleep_for(500ms);
  const std::vector<std::string> lines = monitor_lines(domain, pki.identity("watcher"), 4.0);
  t.join();
  if (rogue_result != nullptr) *rogue_result = rogue;
  return lines;
}

TEST(DdsSecurity, TheOperatorsCommandsReachTheLoopWithItsAuthenticatedName) {
  Pki pki;
  ASSERT_TRUE(pki.ok());
  SecureDaemon d(107, pki);
  const Result r = run(kBin + "crane-cmd" + tool_args(107) + " --timeout 20 --security " +
                       pki.identity("alice") + " estop");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_APPLIED\""));
  EXPECT_THAT(r.out, HasSubstr("\"command_sender\":\"alice\""));
  const auto cmds = d.commands();
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_EQ(cmds[0].kind, CommandKind::kEstop);
  EXPECT_STREQ(cmds[0].sender, "alice");
  EXPECT_TRUE(cmds[0].authenticated);
  // And the monitor certificate sees this craned's state.
  const auto lines = monitor_lines(107, pki.identity("watcher"), 3.0);
  EXPECT_GE(count_containing(lines, "\"x_m\":1.5"), 1) << ::testing::PrintToString(lines);
}

TEST(DdsSecurity, AParticipantWithoutACertificateReachesNothing) {
  Pki pki;
  ASSERT_TRUE(pki.ok());
  SecureDaemon d(108, pki);
  // crane-cmd without security: never matched, times out (exit 3).
  const Result cmd = run(kBin + "crane-cmd" + tool_args(108) + " --timeout 3 --sender eve estop");
  EXPECT_EQ(cmd.exit_code, 3) << cmd.out;
  // A rogue without a certificate publishing state and commands meanwhile.
  const auto lines = rogue_while_monitoring(108, pki, "--sender eve");
  EXPECT_GE(count_containing(lines, "\"x_m\":1.5"), 1) << "the real craned is seen";
  EXPECT_EQ(count_containing(lines, "\"x_m\":200"), 0) << "the rogue's state is not";
  EXPECT_FALSE(from(d.commands(), "eve")) << "no rogue command reached the loop's queues";
  EXPECT_TRUE(d.commands().empty());
}

TEST(DdsSecurity, ACertificateFromAnotherCaReachesNothing) {
  Pki pki;
  ASSERT_TRUE(pki.ok());
  SecureDaemon d(109, pki);
  // "alice" as the other CA made her: same name, same permissions text.
  const Result cmd = run(kBin + "crane-cmd" + tool_args(109) + " --timeout 3 --security " +
                         pki.foreign("alice") + " estop");
  EXPECT_EQ(cmd.exit_code, 3) << cmd.out;
  const auto lines =
      rogue_while_monitoring(109, pki, "--sender alice --security " + pki.foreign("alice"));
  EXPECT_GE(count_containing(lines, "\"x_m\":1.5"), 1);
  EXPECT_EQ(count_containing(lines, "\"x_m\":200"), 0);
  EXPECT_TRUE(d.commands().empty());
}

TEST(DdsSecurity, AMonitorCertificateCannotCommandNorPublishState) {
  Pki pki;
  ASSERT_TRUE(pki.ok());
  SecureDaemon d(110, pki);
  const Result cmd = run(kBin + "crane-cmd" + tool_args(110) + " --timeout 3 --security " +
                         pki.identity("watcher") + " estop");
  EXPECT_EQ(cmd.exit_code, 4) << cmd.out;
  EXPECT_THAT(cmd.out, HasSubstr("Not Allowed By Security"));
  const Result state = run(kBin + "dds-rogue --domain 110 --crane-id " + std::string(kCrane) +
                           " --seconds 0 --only state --security " + pki.identity("watcher"));
  EXPECT_EQ(state.exit_code, 4) << state.out;

  // The same certificate with a permissions document that grants commands,
  // signed by a permissions CA of its own: its participant starts, but
  // craned refuses the permissions at the handshake: nothing reaches it.
  const std::string forged = pki.root() + "/forged";
  fs::create_directories(forged);
  for (const char* f : {"cert.pem", "key.pem", "identity_ca.pem", "governance.p7s"}) {
    fs::copy_file(pki.identity("watcher") + "/" + f, forged + "/" + f);
  }
  const std::string theirs = pki.root() + "/theirs";
  fs::copy_file(theirs + "/permissions_ca.pem", forged + "/permissions_ca.pem");
  std::ifstream in(pki.identity("alice") + "/permissions.xml");
  std::stringstream text;
  text << in.rdbuf();
  std::string xml = text.str();
  const auto replace = [&](const std::string& a, const std::string& b) {
    for (std::size_t at = xml.find(a); at != std::string::npos; at = xml.find(a, at + b.size())) {
      xml.replace(at, a.size(), b);
    }
  };
  replace("CN=alice,OU=operator", "CN=watcher,OU=monitor");
  replace("/alice<", "/watcher<");
  std::ofstream(forged + "/permissions.xml") << xml;
  // The attacker's governance must be signed by its CA too, or its own participant fails.
  ASSERT_EQ(run("openssl smime -sign -text -in " + theirs + "/governance.xml -out " + forged +
                "/governance.p7s -signer " + theirs + "/ca/permissions_ca.pem -inkey " + theirs +
                "/ca/permissions_ca.key")
                .exit_code,
            0);
  ASSERT_EQ(run("openssl smime -sign -text -in " + forged + "/permissions.xml -out " + forged +
                "/permissions.p7s -signer " + theirs + "/ca/permissions_ca.pem -inkey " + theirs +
                "/ca/permissions_ca.key")
                .exit_code,
            0);
  Result rogue;
  const auto lines = rogue_while_monitoring(
      110, pki, "--only commands --sender watcher --security " + forged, &rogue);
  EXPECT_THAT(rogue.out, HasSubstr("command writers created")) << "the forgery is self-consistent";
  EXPECT_GE(count_containing(lines, "\"x_m\":1.5"), 1);
  EXPECT_EQ(count_containing(lines, "\"x_m\":200"), 0);
  EXPECT_TRUE(d.commands().empty()) << "no forged command reached the loop";
}

TEST(DdsSecurity, AnOperatorCommandsOnlyItsOwnCranesAndOnlyUnderItsOwnName) {
  Pki pki;
  ASSERT_TRUE(pki.ok());
  SecureDaemon d(111, pki);
  // bob may command other-crane only.
  const Result bob = run(kBin + "crane-cmd" + tool_args(111) + " --timeout 3 --security " +
                         pki.identity("bob") + " stop");
  EXPECT_EQ(bob.exit_code, 4) << bob.out;
  // alice cannot write as bob (his partition).
  const Result as_bob = run(kBin + "crane-cmd" + tool_args(111) + " --timeout 3 --security " +
                            pki.identity("alice") + " --sender bob stop");
  EXPECT_EQ(as_bob.exit_code, 4) << as_bob.out;
  EXPECT_TRUE(d.commands().empty());
  // craned of other-crane cannot publish our crane's state.
  const Result other =
      run(kBin + "dds-rogue --domain 111 --crane-id " + std::string(kCrane) +
          " --seconds 0 --only state --security " + pki.identity("craned.other-crane"));
  EXPECT_EQ(other.exit_code, 4) << other.out;
}

TEST(DdsSecurity, CranedPkiRevokesACertificate) {
  Pki pki;
  ASSERT_TRUE(pki.ok());
  const std::string ours = pki.root() + "/ours";
  ASSERT_EQ(run(kPkiTool + " revoke " + ours + " alice").exit_code, 0);
  const Result crl = run("openssl crl -in " + ours + "/crl.pem -noout -text");
  const Result serial =
      run("openssl x509 -in " + pki.identity("alice") + "/cert.pem -noout -serial");
  ASSERT_EQ(crl.exit_code, 0) << crl.out;
  std::string hex = serial.out.substr(serial.out.find('=') + 1);
  while (!hex.empty() && (hex.back() == '\n' || hex.back() == '\r')) hex.pop_back();
  ASSERT_FALSE(hex.empty()) << serial.out;
  EXPECT_THAT(crl.out, HasSubstr(hex)) << serial.out;
  // Deployed to craned, the CRL makes it refuse alice.
  fs::copy_file(ours + "/crl.pem", pki.identity(std::string("craned.") + kCrane) + "/crl.pem",
                fs::copy_options::overwrite_existing);
  SecureDaemon d(112, pki);
  const Result cmd = run(kBin + "crane-cmd" + tool_args(112) + " --timeout 3 --security " +
                         pki.identity("alice") + " stop");
  EXPECT_NE(cmd.exit_code, 0) << cmd.out;
  EXPECT_TRUE(d.commands().empty());
}

}  // namespace
}  // namespace craned::dds
