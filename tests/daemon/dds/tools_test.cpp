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

#include "craned/dds/bridge.hpp"

namespace craned::dds {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using namespace std::chrono_literals;

const std::string kBin = CRANED_BINARY_DIR "/bin/";
const std::string kConfig = CRANED_SOURCE_DIR "/config/cyclonedds.xml";
constexpr const char* kCrane = "tools-crane";

struct Result {
  int exit_code = -1;
  std::string out;
};

// Runs a shell command line, returns its exit code and standard output.
Result run(const std::string& command) {
  Result r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string dds_args(std::uint32_t domain) {
  return " --domain " + std::to_string(domain) + " --crane-id " + kCrane + " --dds-config " +
         kConfig;
}

// A DdsBridge plus a stand-in for the real-time loop.
class FakeDaemon {
 public:
  explicit FakeDaemon(std::uint32_t domain) : channels_(std::make_unique<RtChannels>()) {
    DdsBridgeConfig c;
    c.domain_id = domain;
    c.crane_id = kCrane;
    c.dds_config = loopback_config_xml();
    c.commands.x_min_m = 0.0;
    c.commands.x_max_m = 10.0;
    bridge_ = std::make_unique<DdsBridge>(c, *channels_);
    bridge_->start();
    loop_ = std::thread([this] {
      StateRecord s;
      s.mode = Mode::kIdle;
      while (!stop_) {
        s.cycle++;
        s.stamp_ns = monotonic_ns();
        s.x_m = 1.5;
        channels_->state.try_push(s);
        CommandRecord cmd;
        while (channels_->commands.try_pop(cmd)) {
          std::lock_guard<std::mutex> lock(mutex_);
          commands_.push_back(cmd);
        }
        std::this_thread::sleep_for(20ms);
      }
    });
  }
  ~FakeDaemon() {
    stop_ = true;
    loop_.join();
    bridge_->stop();
  }
  std::vector<CommandRecord> commands() {
    std::lock_guard<std::mutex> lock(mutex_);
    return commands_;
  }

 private:
  std::unique_ptr<RtChannels> channels_;
  std::unique_ptr<DdsBridge> bridge_;
  std::atomic<bool> stop_{false};
  std::thread loop_;
  std::mutex mutex_;
  std::vector<CommandRecord> commands_;
};

TEST(CraneMonitor, OnceJsonPrintsOneStateObjectWithEveryField) {
  FakeDaemon daemon(81);
  const Result r = run(kBin + "crane-monitor" + dds_args(81) + " --once --json --timeout 30");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, StartsWith(std::string("{\"crane_id\":\"") + kCrane + "\""));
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

TEST(CraneCmd, GotoInsideTheLimitsIsAcceptedAndReachesTheLoop) {
  FakeDaemon daemon(83);
  const Result r = run(kBin + "crane-cmd" + dds_args(83) + " --timeout 30 goto 3.5");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_ACCEPTED\""));
  EXPECT_THAT(r.out, HasSubstr("\"reason\":\"GOTO target_m = 3.5 m\""));
  EXPECT_THAT(r.out, HasSubstr("\"x_m\":1.5"));  // the state when it was accepted
  // The answer is sent after the command was queued for the loop.
  bool seen = false;
  for (int i = 0; i < 1000 && !seen; ++i) {
    for (const auto& c : daemon.commands())
      seen |= c.kind == CommandKind::kGoto && c.target_m == 3.5;
    if (!seen) std::this_thread::sleep_for(10ms);
  }
  EXPECT_TRUE(seen);
}

TEST(CraneCmd, GotoOutsideTheLimitsIsRejectedWithTheReason) {
  FakeDaemon daemon(84);
  const Result r = run(kBin + "crane-cmd" + dds_args(84) + " --timeout 30 goto 99");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_REJECTED\""));
  EXPECT_THAT(r.out, HasSubstr("target_m = 99: outside the travel limits [0, 10] m"));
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
  FakeDaemon daemon(86);
  const Result r = run("CYCLONEDDS_URI=file://" + kConfig + " " + kBin + "crane-cmd --domain 86" +
                       " --crane-id " + kCrane + " --timeout 30 stop");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("\"kind\":\"COMMAND_ACCEPTED\""));
}

}  // namespace
}  // namespace craned::dds
