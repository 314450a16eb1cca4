// What the UML CAN tests share: the interface, a sleep, and crane-drive-sim
// as a child process (its CiA 402 drive node 1 and CiA 406 encoder node 2 on
// vcan0). Header-only; used by test_uml_socketcan.cpp and test_uml_replay.cpp.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "craned/drivers/types.hpp"

namespace craned::drivers::canopen {

inline constexpr TimeNs kMs = 1'000'000;
inline const char* kIface = "vcan0";

inline std::string iface() {
  const char* e = std::getenv("CRANED_CAN_IFACE");
  return e ? e : kIface;
}

inline void sleep_ms(int ms) {
  timespec ts{ms / 1000, (ms % 1000) * 1'000'000L};
  clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, nullptr);
}

/// crane-drive-sim as a child process: commands on its stdin, events in a file.
class DriveSim {
 public:
  explicit DriveSim(const std::vector<std::string>& extra = {}) {
    const char* bin_env = std::getenv("CRANED_DRIVE_SIM");
    const std::string bin =
        bin_env ? bin_env : std::string(CRANED_BINARY_DIR) + "/bin/crane-drive-sim";
    static int count = 0;
    log_ = std::string(std::getenv("CRANED_UML_LOG_DIR") ? std::getenv("CRANED_UML_LOG_DIR")
                                                         : "/tmp") +
           "/drive-sim-" + std::to_string(getpid()) + "-" + std::to_string(++count) + ".jsonl";
    ::unlink(log_.c_str());  // an older run's file must not pass for this one's
    int in[2];
    if (pipe(in) != 0) throw std::runtime_error("pipe");
    pid_ = fork();
    if (pid_ == 0) {
      dup2(in[0], STDIN_FILENO);
      close(in[1]);
      const int out = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(out, STDOUT_FILENO);
      std::vector<std::string> args = {bin,     "--iface",
                                       iface(), "--drive-node",
                                       "1",     "--encoder-node",
                                       "2",     "--drum-radius-m",
                                       "0.05",  "--gear-ratio",
                                       "10",    "--rated-torque-nm",
                                       "0.5",   "--counts-per-motor-rev",
                                       "4096",  "--encoder-steps",
                                       "4096",  "--encoder-zero",
                                       "1000",  "--initial-theta",
                                       "0.01"};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(bin.c_str(), argv.data());
      _exit(127);
    }
    close(in[0]);
    stdin_ = in[1];
    // Wait for both nodes' boot-up before talking to them.
    for (int i = 0; i < 500 && !booted(); ++i) sleep_ms(10);
  }
  bool booted() const {
    const std::string text = log();
    return text.find("\"node\":2,\"event\":\"boot-up\"") != std::string::npos;
  }
  ~DriveSim() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    if (stdin_ >= 0) close(stdin_);
  }
  void command(const std::string& line) {
    const std::string l = line + "\n";
    ASSERT_EQ(write(stdin_, l.data(), l.size()), static_cast<ssize_t>(l.size()));
  }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  /// The "drive" field of the newest status event, after asking for one.
  std::string drive_state() {
    command("status");
    for (int i = 0; i < 100; ++i) {
      sleep_ms(10);
      const std::string text = log();
      const auto pos = text.rfind("\"event\":\"status\"");
      if (pos == std::string::npos || pos <= last_status_) continue;
      last_status_ = pos;
      const auto d = text.find("\"drive\":\"", pos);
      if (d == std::string::npos) continue;
      const auto start = d + 9;
      return text.substr(start, text.find('"', start) - start);
    }
    return "no status";
  }

 private:
  pid_t pid_ = -1;
  int stdin_ = -1;
  std::string log_;
  std::size_t last_status_ = 0;
};

/// The canopen_cia406 parameters for crane-drive-sim's encoder (node 2),
/// with the relaxed UML timeouts.
inline std::string encoder_yaml() {
  return "interface: " + iface() +
         "\nnode_id: 2\nsteps_per_rev: 4096\nzero_offset_counts: 1000\nmax_rate_radps: 1\n"
         "cyclic_period_ms: 10\nstale_ms: 1000\nsdo_timeout_ms: 1000\nstart_timeout_ms: 3000\n";
}

}  // namespace craned::drivers::canopen
