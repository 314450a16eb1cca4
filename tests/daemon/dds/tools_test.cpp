// crane-monitor and crane-cmd against a DdsBridge in this process, over UDP
// on loopback (the tools are separate processes using config/cyclonedds.xml).
// A small thread plays the real-time loop: it pushes a StateRecord every
// 20 ms and takes the commands. Each TEST has its own DDS domain.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "dds_test_support.hpp"

namespace craned::dds {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using namespace std::chrono_literals;

const std::string kBin = CRANED_BINARY_DIR "/bin/";
const std::string kConfig = CRANED_SOURCE_DIR "/config/cyclonedds.xml";
constexpr const char* kCrane = "tools-crane";

using testing::FakeDaemon;
using testing::Result;
using testing::run;

std::string dds_args(std::uint32_t domain) {
  return " --domain " + std::to_string(domain) + " --crane-id " + kCrane + " --dds-config " +
         kConfig;
}

// A DdsBridge plus the stand-in loop (dds_test_support.hpp) on `domain`.
TEST(CraneMonitor, OnceJsonPrintsOneStateObjectWithEveryField) {
  FakeDaemon daemon(testing::test_bridge_config(81, kCrane));
  const Result r = run(kBin + "crane-monitor" + dds_args(81) + " --once --json --timeout 30");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out,
              StartsWith(std::string("{\"type\":\"state\",\"crane_id\":\"") + kCrane + "\""));
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "exactly one line: " << r.out;
  for (const records::FieldInfo& f : records::kCycleFields) {
    if (!f.dds) continue;
    EXPECT_THAT(r.out, HasSubstr(std::string("\"") + f.name + "\":")) << f.name;
  }
  EXPECT_THAT(r.out, HasSubstr("\"mode\":\"IDLE\""));
  EXPECT_THAT(r.out, HasSubstr("\"x_m\":1.5"));
}

TEST(CraneMonitor, OnceFailsWhenNoStateArrives) {
  const Result r = run(kBin + "crane-monitor" + dds_args(82) + " --once --timeout 1 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("no craned/state sample"));
}

TEST(CraneCmd, GotoInsideTheLimitsIsAppliedByTheLoopAndExitsZero) {
  FakeDaemon daemon(testing::test_bridge_config(83, kCrane));
  const Result r = run(kBin + "crane-cmd" + dds_args(83) + " --timeout 30 goto 3.5");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_APPLIED\""));
  EXPECT_THAT(r.out, HasSubstr("\"reason\":\"GOTO target_m = 3.5 m applied\""));
  EXPECT_THAT(r.out, HasSubstr("\"x_m\":1.5"));  // the state when the loop applied it
  // The verdict comes from the loop, after it took the command.
  bool seen = false;
  for (int i = 0; i < 1000 && !seen; ++i) {
    for (const auto& c : daemon.commands())
      seen |= c.kind == CommandKind::kGoto && c.target_m == 3.5;
    if (!seen) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(seen);
}

TEST(CraneCmd, GotoOutsideTheLimitsIsRejectedWithTheReason) {
  FakeDaemon daemon(testing::test_bridge_config(84, kCrane));
  const Result r = run(kBin + "crane-cmd" + dds_args(84) + " --timeout 30 goto 99 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_REJECTED\""));
  EXPECT_THAT(r.out, HasSubstr("target_m = 99: outside the travel limits [0, 10] m"));
  EXPECT_THAT(r.out, HasSubstr("rejected by craned: GOTO rejected: target_m = 99"));
}

TEST(CraneCmd, ACommandTheLoopRefusesExitsOneWithTheLoopsExactReason) {
  FakeDaemon daemon(testing::test_bridge_config(105, kCrane));
  const Result r = run(kBin + "crane-cmd" + dds_args(105) + " --timeout 30 resume 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_REFUSED\""));
  EXPECT_THAT(r.out, HasSubstr("refused by the control loop: RESUME refused: corridor clear for "
                               "0.4 s of 2.0 s"));
}

TEST(CraneCmd, EstopGoesOverTheStopTopicAndIsApplied) {
  FakeDaemon daemon(testing::test_bridge_config(106, kCrane));
  const Result r = run(kBin + "crane-cmd" + dds_args(106) + " --timeout 30 estop");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_APPLIED\""));
  bool seen = false;
  for (const auto& c : daemon.commands()) seen |= c.kind == CommandKind::kEstop;
  EXPECT_TRUE(seen);
}

TEST(CraneCmd, HelpDocumentsTheExitCodes) {
  const Result r = run(kBin + "crane-cmd --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("Exit status:\n  0  applied (COMMAND_APPLIED)\n"
                               "  1  refused or rejected"));
  EXPECT_THAT(r.out, HasSubstr("  3  timeout"));
}

TEST(CraneCmd, BadArgumentsExitWithTwo) {
  const std::string cmd = kBin + "crane-cmd --dds-config " + kConfig;
  EXPECT_EQ(run(cmd + " goto abc 2>&1").exit_code, 2);
  EXPECT_EQ(run(cmd + " goto inf 2>&1").exit_code, 2);
  EXPECT_EQ(run(cmd + " goto 2>&1").exit_code, 2);
  EXPECT_EQ(run(cmd + " 2>&1").exit_code, 2);
  EXPECT_EQ(run(cmd + " fly 2>&1").exit_code, 2);
  EXPECT_EQ(run(cmd + " --domain 999 stop 2>&1").exit_code, 2);
  EXPECT_EQ(run(cmd + " --crane-id 'a b' stop 2>&1").exit_code, 2);
  EXPECT_EQ(run(kBin + "crane-cmd --dds-config /nonexistent.xml stop 2>&1").exit_code, 2);
  const Result r = run(cmd + " goto abc 2>&1");
  EXPECT_THAT(r.out, HasSubstr("X = \"abc\""));
}

TEST(CraneCmd, TimesOutWithoutADaemon) {
  const Result r = run(kBin + "crane-cmd" + dds_args(85) + " --timeout 1 stop 2>&1");
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_THAT(r.out, HasSubstr("timeout"));
}

TEST(CraneCmd, UsesCycloneddsUriWhenNoConfigIsGiven) {
  FakeDaemon daemon(testing::test_bridge_config(86, kCrane));
  const Result r = run("CYCLONEDDS_URI=file://" + kConfig + " " + kBin + "crane-cmd --domain 86" +
                       " --crane-id " + kCrane + " --timeout 30 stop");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_APPLIED\""));
}

}  // namespace
}  // namespace craned::dds
