// Test helper: sick-sim (build/bin/sick-sim) as a child process on an
// ephemeral port of 127.0.0.1, and the monotonic clock the tests pass in.
#pragma once

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

#include "craned/drivers/types.hpp"

extern char** environ;

namespace craned::drivers::sick::test {

inline TimeNs mono_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// sick-sim as a child process; killed (SIGTERM) when this goes out of scope.
class Simulator {
 public:
  explicit Simulator(std::vector<std::string> args) {
    const std::string exe = std::string(CRANED_BINARY_DIR) + "/bin/sick-sim";
    args.insert(args.begin(), {exe, "--port", "0"});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    int out[2];
    if (::pipe(out) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, out[0]);
    const int rc = posix_spawn(&pid_, exe.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    if (rc != 0) {
      pid_ = -1;
      ::close(out[0]);
      return;
    }
    // First line: {"event":"listening","host":"127.0.0.1","port":N,...}
    std::string line;
    char c;
    pollfd p{out[0], POLLIN, 0};
    while (line.find('\n') == std::string::npos && ::poll(&p, 1, 10'000) > 0 &&
           ::read(out[0], &c, 1) == 1) {
      line.push_back(c);
    }
    ::close(out[0]);
    const auto at = line.find("\"port\":");
    if (at != std::string::npos) port_ = std::stoi(line.substr(at + 7));
  }
  ~Simulator() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;
  int port() const { return port_; }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
};

}  // namespace craned::drivers::sick::test
