// The craned executable end to end: --check-config exit codes, a run in
// simulated time with its summary and CSV, and SIGTERM in real time (a
// controlled stop, exit 0). DDS is left out (--no-dds): tests/daemon/dds
// covers it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "test_config.hpp"

namespace craned::daemon {
namespace {

using testing::ConfigFixture;
using ::testing::HasSubstr;

const std::string kCraned = std::string(CRANED_BINARY_DIR) + "/bin/craned";

struct Outcome {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Outcome run(const std::string& args) {
  Outcome o;
  const std::string cmd = kCraned + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) o.output.append(buf.data(), n);
  const int status = pclose(p);
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CranedCli, CheckConfigAcceptsTheDefaultConfiguration) {
  ConfigFixture f;
  const Outcome o = run("--config " + f.write() + " --check-config");
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_THAT(o.output, HasSubstr("configuration OK"));
}

TEST(CranedCli, CheckConfigRejectsAnUnknownKeyWithExitCode2) {
  ConfigFixture f;
  f.root()["loop"]["prioritee"] = 80;
  const std::string file = f.write();
  const Outcome o = run("--config " + file + " --check-config");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_THAT(o.output, HasSubstr(file + ":"));
  EXPECT_THAT(o.output, HasSubstr("loop.prioritee: unknown key"));
}

TEST(CranedCli, ABadDriverTypeStopsTheDaemonBeforeAnythingStarts) {
  ConfigFixture f;
  f.root()["drivers"]["trolley_drive"]["type"] = "warp_drive";
  const std::string csv = f.dir().file("never.csv");
  // Not --check-config: a real start must refuse just the same, and start nothing.
  const Outcome o =
      run("--config " + f.write() + " --clock sim --duration 1 --no-dds --log " + csv);
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_THAT(o.output, HasSubstr("drivers.trolley_drive.type: unknown trolley_drive type"));
  EXPECT_FALSE(std::filesystem::exists(csv)) << "nothing was started";
}

TEST(CranedCli, BadCommandLineIsExitCode2) {
  EXPECT_EQ(run("--config /nonexistent.yaml").exit_code, 2);
  ConfigFixture f;
  EXPECT_EQ(run("--config " + f.write() + " --clock warp").exit_code, 2);
  EXPECT_EQ(run("--config " + f.write() + " --clock sim --no-dds").exit_code, 2)
      << "simulated time needs --duration";
}

TEST(CranedCli, SimulatedTimeRunWritesTheSummaryAndTheLog) {
  ConfigFixture f;
  const std::string summary = f.dir().file("run.json");
  const std::string csv = f.dir().file("run.csv");
  const Outcome o = run("--config " + f.write() + " --clock sim --duration 15 --no-dds --summary " +
                        summary + " --log " + csv);
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const std::string json = read_file(summary);
  for (const char* key : {"brake_time_s", "brake_velocity_mps", "zone_length_m", "stop_position_m",
                          "min_clearance_m", "collision", "max_swing_rad", "max_swing_braking_rad",
                          "stop_time_s", "cycles", "overruns", "latency_us_p50", "latency_us_p99",
                          "latency_us_max", "exec_us_p50", "exec_us_p99", "exec_us_max"}) {
    EXPECT_THAT(json, HasSubstr(std::string("\"") + key + "\": ")) << key;
  }
  EXPECT_THAT(json, HasSubstr("\"collision\": false"));
  EXPECT_THAT(json, HasSubstr("\"overruns\": 0"));
  EXPECT_THAT(json, ::testing::Not(HasSubstr("\"brake_time_s\": null")));
  // 15 s at 20 Hz, plus the cycle that disables the drive.
  EXPECT_THAT(json, HasSubstr("\"cycles\": 301"));
  std::ifstream log(csv);
  std::string line;
  int rows = -1;  // the header
  while (std::getline(log, line)) ++rows;
  EXPECT_EQ(rows, 301);
}

TEST(CranedCli, SigtermInRealTimeIsAControlledStopWithExitCode0) {
  ConfigFixture f;
  const std::string summary = f.dir().file("run.json");
  const std::string csv = f.dir().file("run.csv");
  const std::string config = f.write();
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl(kCraned.c_str(), "craned", "--config", config.c_str(), "--clock", "real", "--no-dds",
          "--summary", summary.c_str(), "--log", csv.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait (bounded) until the loop has run a few cycles, then ask it to stop.
  for (int i = 0; i < 200; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::ifstream in(csv);
    std::string line;
    int rows = 0;
    while (std::getline(in, line)) ++rows;
    if (rows > 20) break;
  }
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  const std::string json = read_file(summary);
  EXPECT_THAT(json, HasSubstr("\"cycles\": "));
  // The crane was moving towards 1.8 m when the signal came: the last logged
  // cycle is the one that disabled the drive, at rest.
  std::ifstream in(csv);
  std::string line, last;
  while (std::getline(in, line)) last = line;
  EXPECT_THAT(last, ::testing::AnyOf(HasSubstr(",IDLE,"), HasSubstr(",HOLDING,"))) << last;
}

}  // namespace
}  // namespace craned::daemon
