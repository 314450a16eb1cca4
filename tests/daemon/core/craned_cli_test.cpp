// The craned executable end to end: --check-config exit codes, a run in
// simulated time with its summary and CSV, and SIGTERM in real time (a
// controlled stop, exit 0). DDS is left out (--no-dds): tests/daemon/dds
// covers it.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "craned/version/version.hpp"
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

// `timeout`: a craned that runs forever (the bug of an accepted --duration
// 0.01) fails the test instead of hanging it (exit 124).
Outcome run(const std::string& args) {
  Outcome o;
  const std::string cmd = "timeout 60 " + kCraned + " " + args + " 2>&1";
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

// README's form, --check-config FILE, and the flag form with --config give
// the same verdict; two different files are a usage error.
TEST(CranedCli, CheckConfigTakesTheFileOrTheConfigOption) {
  ConfigFixture f;
  const std::string file = f.write();
  const Outcome own = run("--check-config " + file);
  EXPECT_EQ(own.exit_code, 0) << own.output;
  EXPECT_THAT(own.output, HasSubstr("configuration OK"));
  f.root()["loop"]["prioritee"] = 80;
  const std::string bad = f.write();
  const Outcome refused = run("--check-config " + bad);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_THAT(refused.output, HasSubstr("loop.prioritee: unknown key"));
  const Outcome both = run("--config " + bad + " --check-config");
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_THAT(both.output, HasSubstr("loop.prioritee: unknown key"));
  ConfigFixture other;
  const Outcome two = run("--config " + other.write() + " --check-config " + bad);
  EXPECT_EQ(two.exit_code, 2);
  EXPECT_THAT(two.output, HasSubstr("name different files"));
  const Outcome none = run("--clock sim");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_THAT(none.output, HasSubstr("--config FILE is required"));
}

// --version: the project version and git describe of this build; --help
// ends with every exit code.
TEST(CranedCli, VersionAndExitCodesInHelp) {
  const Outcome v = run("--version");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.output, std::string("craned ") + version::project_version() + " (git " +
                          version::git_describe() + ")\n");
  const Outcome h = run("--help");
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_THAT(h.output, HasSubstr("Exit status:"));
  for (const char* code :
       {"  0  a controlled stop", "  1  a start-up failure",
        "  2  a configuration or command-line error", "  3  another craned runs",
        "  4  after a controlled stop", "  5  a --clock sim run that ended latched"}) {
    EXPECT_THAT(h.output, HasSubstr(code)) << code;
  }
}

TEST(CranedCli, BadCommandLineIsExitCode2) {
  EXPECT_EQ(run("--config /nonexistent.yaml").exit_code, 2);
  ConfigFixture f;
  EXPECT_EQ(run("--config " + f.write() + " --clock warp").exit_code, 2);
  EXPECT_EQ(run("--config " + f.write() + " --clock sim --no-dds").exit_code, 2)
      << "simulated time needs --duration";
}

TEST(CranedCli, ASimulatedRunThatEndsLatchedInFaultExits5) {
  // Without startup.armed craned starts latched and nobody sends a RESET.
  ConfigFixture f;
  f.root().remove("startup");
  const std::string summary = f.dir().file("run.json");
  const Outcome o =
      run("--config " + f.write() + " --clock sim --duration 2 --no-dds --summary " + summary);
  EXPECT_EQ(o.exit_code, 5) << o.output;
  EXPECT_THAT(o.output, HasSubstr("latched in FAULT until an operator's RESET"));
  EXPECT_THAT(o.output, HasSubstr("the simulated run ended latched in FAULT: exit 5"));
  const std::string json = read_file(summary);
  EXPECT_THAT(json, HasSubstr("\"final_mode\": \"FAULT\""));
}

// The stop monitor's history end to end (the state model): the demo's
// braking is judged and persisted in stop_monitor.state_directory; a corrupt
// history there is a start-up error naming the file and the field (exit 1).
TEST(CranedCli, TheStopHistoryIsPersistedAndACorruptOneStopsTheStart) {
  ConfigFixture f;
  f.root()["safe_distance"]["model"] = "state";
  f.root()["safe_distance"]["file"] = testing::source_path("config/safe-distance.yaml");
  const std::string state = f.dir().file("state");
  std::filesystem::create_directory(state);
  f.root()["stop_monitor"]["state_directory"] = state;
  const std::string config = f.write();
  const std::string history = state + "/stop-history.json";
  const Outcome o = run("--config " + config + " --clock sim --duration 20 --no-dds");
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_THAT(o.output, HasSubstr("stop: predicted reach"));
  const std::string json = read_file(history);
  EXPECT_THAT(json, HasSubstr("\"stops\": [{"));
  EXPECT_THAT(json, HasSubstr("\"predicted_reach_m\""));

  std::ofstream(history) << R"({"format": 1, "model_sha256": "x", "region_margin_m": [1, "a"]})";
  const Outcome bad = run("--config " + config + " --clock sim --duration 2 --no-dds");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_THAT(bad.output, HasSubstr(history));
  EXPECT_THAT(bad.output, HasSubstr("region_margin_m"));
}

TEST(CranedCli, HelpDocumentsTheExitCodes) {
  const Outcome o = run("--help");
  EXPECT_EQ(o.exit_code, 0);
  EXPECT_THAT(o.output, HasSubstr("  5  a --clock sim run that ended latched in FAULT or ESTOP"));
  EXPECT_THAT(o.output, HasSubstr("startup.armed"));
}

TEST(CranedCli, SimulatedTimeRunWritesTheSummaryAndTheLog) {
  ConfigFixture f;
  const std::string summary = f.dir().file("run.json");
  const std::string csv = f.dir().file("run.csv");
  const Outcome o = run("--config " + f.write() + " --clock sim --duration 15 --no-dds --summary " +
                        summary + " --log " + csv);
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const std::string json = read_file(summary);
  for (const char* key :
       {"brake_time_s", "brake_velocity_mps", "zone_length_m", "stop_position_m", "min_clearance_m",
        "collision", "max_swing_rad", "max_swing_braking_rad", "stop_time_s", "cycles", "overruns",
        "latency_us_p50", "latency_us_p99", "latency_us_max", "exec_us_p50", "exec_us_p99",
        "exec_us_max", "final_mode", "faults_by_cause"}) {
    EXPECT_THAT(json, HasSubstr(std::string("\"") + key + "\": ")) << key;
  }
  // The demo arms itself, holds in front of the person, and the shutdown's
  // STOP leaves it IDLE; no fault was raised.
  EXPECT_THAT(json, HasSubstr("\"final_mode\": \"IDLE\""));
  EXPECT_THAT(json, HasSubstr("\"drive_command_timeout\": 0"));
  EXPECT_THAT(json, HasSubstr("\"estimate_invalid\": 0"));
  EXPECT_THAT(json, HasSubstr(std::string("\"version\": \"") + version::project_version() + "\""));
  EXPECT_THAT(json,
              HasSubstr(std::string("\"git_describe\": \"") + version::git_describe() + "\""));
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

// Issue 9, item 1, as the issue tried it: the real process stopped by
// SIGSTOP while it moves towards the person, then continued. The sim drive's
// command timeout stops the trolley during the stall; the loop comes back
// to FAULT latched with that cause, never a NaN state, no collision.
TEST(CranedCli, ASigstopOfTheRealProcessWhileMovingEndsLatchedWithoutCollision) {
  for (const int stall_ms : {300, 1100}) {
    SCOPED_TRACE("SIGSTOP for " + std::to_string(stall_ms) + " ms");
    ConfigFixture f;
    const std::string summary = f.dir().file("run.json");
    const std::string csv = f.dir().file("run.csv");
    const std::string config = f.write();
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      execl(kCraned.c_str(), "craned", "--config", config.c_str(), "--clock", "real", "--no-dds",
            "--duration", "7", "--summary", summary.c_str(), "--log", csv.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    // About 1.75 s in (35 cycles logged): moving at speed towards the person.
    for (int i = 0; i < 400; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      std::ifstream in(csv);
      std::string line;
      int rows = 0;
      while (std::getline(in, line)) ++rows;
      if (rows > 35) break;
    }
    ASSERT_EQ(kill(pid, SIGSTOP), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(stall_ms));
    ASSERT_EQ(kill(pid, SIGCONT), 0);
    int status = 0;
    ASSERT_EQ(waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0) << "a real-time run: the final mode does not set the code";
    const std::string json = read_file(summary);
    EXPECT_THAT(json, HasSubstr("\"collision\": false")) << json;
    EXPECT_THAT(json, HasSubstr("\"final_mode\": \"FAULT\"")) << json;
    EXPECT_THAT(json, HasSubstr("\"drive_command_timeout\": 1")) << json;
    // The estimate and the force stay finite in every cycle (the obstacle
    // columns are NaN by design while nothing is tracked).
    std::ifstream in(csv);
    std::string line;
    std::getline(in, line);
    std::vector<std::string> header;
    for (std::stringstream h(line); std::getline(h, line, ',');) header.push_back(line);
    std::vector<std::size_t> columns;
    for (const char* name : {"x_m", "v_mps", "theta_rad", "theta_dot_radps", "force_n"}) {
      const auto it = std::find(header.begin(), header.end(), name);
      ASSERT_NE(it, header.end()) << name;
      columns.push_back(static_cast<std::size_t>(it - header.begin()));
    }
    int rows = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> cells;
      for (std::stringstream r(line); std::getline(r, line, ',');) cells.push_back(line);
      for (const std::size_t c : columns) {
        ASSERT_LT(c, cells.size());
        EXPECT_TRUE(std::isfinite(std::stod(cells[c]))) << header[c] << " in row " << rows;
      }
      ++rows;
    }
    EXPECT_GT(rows, 100);
  }
}

TEST(CranedCli, ADurationOutOfRangeIsRefusedBeforeAnythingStarts) {
  ConfigFixture f;
  const std::string config = f.write();
  const std::string csv = f.dir().file("never.csv");
  // Below one period (0.05 s: 0 cycles would mean "no limit"), not a number,
  // infinite, absurdly long.
  for (const char* d : {"0.01", "0", "-1", "nan", "inf", "1e300", "1e7"}) {
    for (const char* clock : {"real", "sim"}) {
      const Outcome o = run("--config " + config + " --clock " + clock + " --no-dds --duration " +
                            d + " --log " + csv);
      EXPECT_EQ(o.exit_code, 2) << d << " " << clock << ": " << o.output;
      EXPECT_THAT(o.output, HasSubstr("--duration")) << d;
      EXPECT_FALSE(std::filesystem::exists(csv)) << d << ": nothing may start";
    }
  }
  // One period is the shortest run: one cycle, plus the one that disables the drive.
  const std::string summary = f.dir().file("short.json");
  const Outcome o =
      run("--config " + config + " --clock sim --no-dds --duration 0.05 --summary " + summary);
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_THAT(read_file(summary), HasSubstr("\"cycles\": "));
}

TEST(CranedCli, AStopTimeoutOutOfRangeIsRefused) {
  ConfigFixture f;
  const std::string config = f.write();
  for (const char* t : {"0", "0.01", "nan", "61", "-3"}) {
    const Outcome o =
        run("--config " + config + " --clock sim --no-dds --duration 1 --stop-timeout " + t);
    EXPECT_EQ(o.exit_code, 2) << t << ": " << o.output;
    EXPECT_THAT(o.output, HasSubstr("--stop-timeout")) << t;
  }
}

TEST(CranedCli, ASummaryInAMissingFolderFailsAtStartUp) {
  ConfigFixture f;
  const std::string csv = f.dir().file("never.csv");
  const std::string summary = f.dir().file("no-such-folder/run.json");
  const Outcome o = run("--config " + f.write() + " --clock sim --duration 1 --no-dds --summary " +
                        summary + " --log " + csv);
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_THAT(o.output, HasSubstr(summary));
  EXPECT_FALSE(std::filesystem::exists(csv)) << "refused before anything started";
  const Outcome bad_log =
      run("--config " + f.write() + " --clock sim --duration 1 --no-dds --log " +
          f.dir().file("no-such-folder/run.csv"));
  EXPECT_EQ(bad_log.exit_code, 2) << bad_log.output;
  EXPECT_THAT(bad_log.output, HasSubstr("no-such-folder/run.csv"));
}

TEST(CranedCli, WriteErrorsOfTheLogAndTheSummaryAreReportedWithExitCode4) {
  ConfigFixture f;
  const std::string config = f.write();
  // A log that takes nothing at all: found at start-up (the header is flushed).
  Outcome o = run("--config " + config + " --clock sim --duration 1 --no-dds --log /dev/full");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_THAT(o.output, HasSubstr("/dev/full"));
  // A summary that cannot be written: found at exit.
  o = run("--config " + config + " --clock sim --duration 1 --no-dds --summary /dev/full");
  EXPECT_EQ(o.exit_code, 4) << o.output;
  EXPECT_THAT(o.output, HasSubstr("/dev/full: cannot write the summary"));
  // A log that fills up mid-run (a 16 KiB file size limit: the 15 s log is
  // about 60 KiB): the run goes on, the error is reported, exit 4.
  const std::string csv = f.dir().file("full.csv");
  const std::string summary = f.dir().file("full.json");
  const std::string out = f.dir().file("full.out");
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    rlimit limit{16 * 1024, 16 * 1024};
    setrlimit(RLIMIT_FSIZE, &limit);
    signal(SIGXFSZ, SIG_IGN);  // the write fails with EFBIG instead of killing
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    execl(kCraned.c_str(), "craned", "--config", config.c_str(), "--clock", "sim", "--duration",
          "15", "--no-dds", "--log", csv.c_str(), "--summary", summary.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << read_file(out);
  EXPECT_EQ(WEXITSTATUS(status), 4) << read_file(out);
  EXPECT_THAT(read_file(out), HasSubstr(csv + ": cannot write the log"));
  EXPECT_THAT(read_file(summary), HasSubstr("\"cycles\": 301")) << "the run itself went on";
}

TEST(CranedCli, TheFirstCycleIsReleasedOnePeriodAfterASlowActivation) {
  // The swing sensor takes 1.5 s to activate. Released before the
  // activation, the first cycle would wake 1.45 s late (and overrun).
  ConfigFixture f;
  YAML::Node swing;
  swing["plugin"] = CRANED_TEST_PLUGIN_FAKE_SWING;
  swing["parameters"]["theta_rad"] = 0.0;
  swing["parameters"]["activate_delay_s"] = 1.5;
  f.root()["drivers"]["swing_sensor"] = swing;
  const std::string csv = f.dir().file("slow.csv");
  const Outcome o =
      run("--config " + f.write() + " --clock real --duration 1 --no-dds --log " + csv);
  ASSERT_EQ(o.exit_code, 0) << o.output;
  std::ifstream in(csv);
  std::string header, first;
  ASSERT_TRUE(std::getline(in, header) && std::getline(in, first)) << o.output;
  std::vector<std::string> names, cells;
  for (std::stringstream h(header); std::getline(h, names.emplace_back(), ',');) {
  }
  for (std::stringstream r(first); std::getline(r, cells.emplace_back(), ',');) {
  }
  const auto col = std::find(names.begin(), names.end(), "latency_us") - names.begin();
  ASSERT_LT(static_cast<std::size_t>(col), cells.size()) << header;
  // Late by scheduling only, never by the activation (generous: a loaded host).
  EXPECT_LT(std::stod(cells[static_cast<std::size_t>(col)]), 500'000.0) << first;
}

}  // namespace
}  // namespace craned::daemon
