// craned as its own process: one crane id, one daemon (a second craned with
// the same crane id refuses to start, exit 3, and the running one reports
// it); craned with DDS Security from a dds.security section (keys made at
// test time); and the journal's story without DDS (--no-dds).
// DDS domains 113 and 114.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "dds_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using namespace std::chrono_literals;

const std::string kBin = CRANED_BINARY_DIR "/bin/";
const std::string kSrc = CRANED_SOURCE_DIR;

using craned::dds::testing::Result;

Result run(const std::string& command) {
  return craned::dds::testing::run(command + " 2>&1");
}

using craned::dds::testing::eventually;
using craned::dds::testing::make_test_pki;
using craned::dds::testing::read_file;
using craned::dds::testing::security_yaml;

// A folder with config/craned.yaml on `domain` (plus `extra_dds` lines in
// its dds: section) and the files it names.
std::string make_config(const std::string& name, int domain, const std::string& extra_dds = "") {
  char tmpl[] = "/tmp/craned-proc-test-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  std::string yaml = read_file(kSrc + "/config/craned.yaml");
  const std::string from = "domain_id: 0";
  yaml.replace(yaml.find(from), from.size(), "domain_id: " + std::to_string(domain));
  if (!extra_dds.empty()) {
    const std::string key = "  crane_id: crane-1\n";
    yaml.replace(yaml.find(key), key.size(), key + extra_dds);
  }
  std::ofstream(dir + "/" + name) << yaml;
  for (const char* f : {"crane.yaml", "safe-distance.yaml", "cyclonedds.xml"}) {
    fs::copy_file(kSrc + "/config/" + f, dir + "/" + f);
  }
  return dir;
}

// craned in the background; its pid, its output in `log`.
int start_craned(const std::string& config, const std::string& log, const std::string& args) {
  const std::string pidfile = log + ".pid";
  const std::string cmd = "sh -c 'echo $$ > " + pidfile + "; exec " + kBin + "craned --config " +
                          config + " " + args + "' >" + log + " 2>&1 &";
  if (std::system(cmd.c_str()) != 0) return -1;
  int pid = -1;
  eventually(
      [&] {
        std::ifstream in(pidfile);
        return static_cast<bool>(in >> pid);
      },
      10s);
  return pid;
}

bool running(const std::string& log) {
  return read_file(log).find("control loop running") != std::string::npos;
}

TEST(CranedProcess, ASecondCranedWithTheSameCraneIdRefusesToStartAndTheFirstReportsIt) {
  const std::string dir = make_config("craned.yaml", 113, "  duplicate_check_s: 10\n");
  const std::string log_a = dir + "/a.log";
  const int pid = start_craned(dir + "/craned.yaml", log_a, "--clock real --duration 60");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(eventually([&] { return running(log_a); }, 30s)) << read_file(log_a);
  // Security off: said at start-up, as a warning.
  EXPECT_THAT(read_file(log_a), HasSubstr("DDS Security is OFF"));

  const Result b = run(kBin + "craned --config " + dir + "/craned.yaml --clock real --duration 5");
  EXPECT_EQ(b.exit_code, 3) << b.out;
  EXPECT_THAT(b.out,
              HasSubstr("another craned already runs with crane id crane-1 on DDS domain 113"));
  EXPECT_THAT(b.out, Not(HasSubstr("control loop running")));

  EXPECT_TRUE(eventually(
      [&] {
        return read_file(log_a).find(
                   "another participant writes craned/state for crane id "
                   "crane-1") != std::string::npos;
      },
      10s))
      << read_file(log_a);
  const Result events = run("timeout -s INT 3 " + kBin +
                            "crane-monitor --domain 113 --crane-id crane-1 --json --dds-config " +
                            dir + "/cyclonedds.xml");
  EXPECT_THAT(events.out, HasSubstr("\"kind\":\"CRANE_ID_CONFLICT\""));
  EXPECT_THAT(events.out, HasSubstr("\"kind\":\"STARTED\",\"mode_from\":\"IDLE\""));
  kill(pid, SIGTERM);
  EXPECT_TRUE(
      eventually([&] { return read_file(log_a).find("stopped after") != std::string::npos; }, 30s));
  fs::remove_all(dir);
}

TEST(CranedProcess, WithDdsSecurityOnlyItsCertificatesReachIt) {
  char tmpl[] = "/tmp/craned-proc-pki-XXXXXX";
  const std::string pki = mkdtemp(tmpl);
  const std::string id = make_test_pki(kSrc + "/tools/craned-pki", pki);
  ASSERT_FALSE(id.empty()) << "craned-pki failed";
  const std::string dir = make_config("craned.yaml", 114, security_yaml(id));
  const std::string log = dir + "/craned.log";
  const int pid = start_craned(dir + "/craned.yaml", log, "--clock real --duration 60");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(eventually([&] { return running(log); }, 30s)) << read_file(log);
  EXPECT_THAT(read_file(log), HasSubstr("DDS Security on: identity craned.crane-1"));

  const std::string dds =
      " --domain 114 --crane-id crane-1 --dds-config " + dir + "/cyclonedds.xml";
  const Result seen = run(kBin + "crane-monitor" + dds + " --once --json --timeout 20 --security " +
                          pki + "/watcher");
  EXPECT_EQ(seen.exit_code, 0) << seen.out;
  const Result open = run(kBin + "crane-monitor" + dds + " --once --json --timeout 3");
  EXPECT_EQ(open.exit_code, 1) << "an open participant sees nothing: " << open.out;
  const Result rogue = run(kBin + "crane-cmd" + dds + " --timeout 3 stop");
  EXPECT_EQ(rogue.exit_code, 3) << rogue.out;
  // The real loop's verdict, for the authenticated operator.
  const Result stop =
      run(kBin + "crane-cmd" + dds + " --timeout 20 --security " + pki + "/alice stop");
  EXPECT_EQ(stop.exit_code, 0) << stop.out << read_file(log);
  EXPECT_THAT(stop.out, HasSubstr("\"kind\":\"COMMAND_APPLIED\""));
  EXPECT_THAT(stop.out, HasSubstr("\"command_sender\":\"alice\""));
  kill(pid, SIGTERM);
  EXPECT_TRUE(
      eventually([&] { return read_file(log).find("stopped after") != std::string::npos; }, 30s));
  // The journal has the verdict (and no command line per command at info).
  EXPECT_THAT(read_file(log), HasSubstr("command #"));
  fs::remove_all(dir);
  fs::remove_all(pki);
}

TEST(CranedProcess, WithoutDdsTheJournalStillTellsTheStory) {
  const std::string dir = make_config("craned.yaml", 0);
  const Result r =
      run(kBin + "craned --config " + dir + "/craned.yaml --clock sim --duration 8 --no-dds");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  // The STARTED event carries the version (craned X.Y.Z (git DESCRIBE) started ...).
  EXPECT_THAT(r.out, ::testing::ContainsRegex("craned [0-9]+\\.[0-9]+\\.[0-9]+ \\(git [^)]+\\) "
                                              "started without DDS; armed at start "
                                              "\\(startup.armed\\) \\(mode IDLE\\)"));
  EXPECT_THAT(r.out, HasSubstr("mode IDLE -> MOVING"));
  EXPECT_THAT(r.out, HasSubstr("brake decision: obstacle at"));
  EXPECT_THAT(r.out, HasSubstr("inside the danger zone of"));
  EXPECT_THAT(r.out, HasSubstr("mode MOVING -> BRAKING"));
  EXPECT_THAT(r.out, HasSubstr("craned stopping"));
  fs::remove_all(dir);
}

}  // namespace
