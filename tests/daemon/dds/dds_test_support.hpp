// Shared by the DDS integration tests: running a command line, and a
// DdsBridge with a stand-in for the real-time loop.
#pragma once

#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "craned/dds/bridge.hpp"
#include "craned/dds/event_hub.hpp"
#include "craned/dds/verdicts.hpp"

namespace craned::dds::testing {

struct Result {
  int exit_code = -1;
  std::string out;
};

/// Runs a shell command line; its exit code and standard output.
inline Result run(const std::string& command) {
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

/// The whole of a text file ("" when it cannot be read).
inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Polls `pred` every 50 ms for up to `limit`; its last value.
template <typename Pred>
bool eventually(Pred pred, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return pred();
}

/// Makes a PKI in `pki` with `pki_tool` (tools/craned-pki): the CAs, the
/// daemon identity crane-1, the operator alice (for crane-1) and the monitor
/// watcher. Returns the daemon's identity folder (with a trailing '/'), or ""
/// when a step fails.
inline std::string make_test_pki(const std::string& pki_tool, const std::string& pki) {
  const std::string tool = pki_tool + " ";
  for (const std::string& step :
       {"init " + pki, "daemon " + pki + " crane-1", "operator " + pki + " alice crane-1",
        "monitor " + pki + " watcher"}) {
    if (run(tool + step).exit_code != 0) return "";
  }
  return pki + "/craned.crane-1/";
}

/// The `security:` lines of a `dds:` section (indented two spaces) naming the
/// files of the identity folder `id` that make_test_pki() made.
inline std::string security_yaml(const std::string& id) {
  return "  security:\n    identity_ca: " + id + "identity_ca.pem\n    permissions_ca: " + id +
         "permissions_ca.pem\n    governance: " + id + "governance.p7s\n    certificate: " + id +
         "cert.pem\n    private_key: " + id + "key.pem\n    permissions: " + id +
         "permissions.p7s\n    crl: " + id + "crl.pem\n";
}

/// A DdsBridge (and its EventHub) plus a stand-in for the real-time loop:
/// a state every 20 ms at x = 1.5 m; every command it takes is remembered
/// and answered with the loop's verdict (CycleCommands): applied, except
/// RESUME, which it refuses with the reason the loop will give.
class FakeDaemon {
 public:
  explicit FakeDaemon(DdsBridgeConfig c)
      : channels_(std::make_unique<RtChannels>()), hub_(channels_->events) {
    bridge_ = std::make_unique<DdsBridge>(std::move(c), *channels_, hub_);
    hub_.add_sink(*bridge_);
    hub_.start();
    bridge_->start();
    loop_ = std::thread([this] {
      StateRecord s;
      s.mode = Mode::kIdle;
      CycleCommands cycle;
      while (!stop_) {
        s.cycle++;
        s.stamp_ns = monotonic_ns();
        s.x_m = 1.5;
        channels_->state.try_push(s);
        cycle.clear();
        CommandRecord cmd;
        while (channels_->stops.try_pop(cmd) || channels_->commands.try_pop(cmd)) {
          cycle.add(cmd);
          std::lock_guard<std::mutex> lock(mutex_);
          commands_.push_back(cmd);
        }
        cycle.refuse(CommandKind::kResume, "RESUME refused: corridor clear for 0.4 s of 2.0 s");
        cycle.finish(s.stamp_ns, s.mode, s.mode, s,
                     [this](const EventRecord& v) { (void)channels_->events.try_push(v); });
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }
  ~FakeDaemon() {
    stop_ = true;
    loop_.join();
    hub_.stop();
    bridge_->stop();
  }
  FakeDaemon(const FakeDaemon&) = delete;
  FakeDaemon& operator=(const FakeDaemon&) = delete;

  std::vector<CommandRecord> commands() {
    std::lock_guard<std::mutex> lock(mutex_);
    return commands_;
  }
  const DdsBridge& bridge() const { return *bridge_; }

 private:
  std::unique_ptr<RtChannels> channels_;
  EventHub hub_;
  std::unique_ptr<DdsBridge> bridge_;
  std::atomic<bool> stop_{false};
  std::thread loop_;
  std::mutex mutex_;
  std::vector<CommandRecord> commands_;
};

/// The loopback bridge configuration of the tests: travel limits [0, 10] m.
inline DdsBridgeConfig test_bridge_config(std::uint32_t domain, const char* crane_id) {
  DdsBridgeConfig c;
  c.domain_id = domain;
  c.crane_id = crane_id;
  c.dds_config = loopback_config_xml();
  c.commands.x_min_m = 0.0;
  c.commands.x_max_m = 10.0;
  return c;
}

}  // namespace craned::dds::testing
