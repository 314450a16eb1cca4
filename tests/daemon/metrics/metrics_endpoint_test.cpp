// craned's Prometheus endpoint end to end: craned in simulated time with
// metrics on a free loopback port, GET /metrics over a plain socket, the
// text exposition parsed and its values checked against what the run must
// show (the demo's braking decision and HOLDING, cycles growing between two
// scrapes; a stale encoder and its fault). A port in use is a start-up
// error naming the address (exit 1), before anything moves. Sockets:
// integration (run under the integration lock).
#include <arpa/inet.h>
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <thread>

#include "craned/version/version.hpp"
#include "exposition.hpp"
#include "test_config.hpp"

namespace craned::daemon {
namespace {

using metrics::testing::Exposition;
using metrics::testing::parse_exposition;
using testing::ConfigFixture;
using ::testing::HasSubstr;

const std::string kCraned = std::string(CRANED_BINARY_DIR) + "/bin/craned";

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A TCP socket on 127.0.0.1 (port 0: the kernel picks a free one).
struct Listener {
  int fd = -1;
  int port = 0;
  explicit Listener(bool listen_too) {
    fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t n = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
    port = ntohs(a.sin_port);
    if (listen_too) {
      EXPECT_EQ(::listen(fd, 1), 0);
    }
  }
  ~Listener() { close(); }
  void close() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
};

/// A free loopback port (bound and released: another process could take it
/// meanwhile, which a clear start-up error would then show).
int free_port() {
  Listener l(false);
  return l.port;
}

/// GET /metrics on 127.0.0.1:port; nullopt when nothing answers (yet).
/// Bounded: 2 s receive timeout.
std::optional<std::string> scrape(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  timeval tv{2, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return std::nullopt;
  }
  const std::string request =
      "GET /metrics HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) !=
      static_cast<ssize_t>(request.size())) {
    ::close(fd);
    return std::nullopt;
  }
  std::string response;
  char buf[8192];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    response.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  const std::size_t body = response.find("\r\n\r\n");
  if (response.rfind("HTTP/1.1 200", 0) != 0 || body == std::string::npos) {
    ADD_FAILURE() << "not a 200 answer: " << response.substr(0, 200);
    return std::nullopt;
  }
  EXPECT_THAT(response.substr(0, body), HasSubstr("Content-Type: text/plain"));
  std::string text = response.substr(body + 4);
  // prometheus-cpp answers without chunking when the client asks for none.
  return text;
}

/// craned in simulated time (long enough to be scraped; SIGTERM ends it).
class Craned {
 public:
  Craned(const std::string& config, const std::string& log) {
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      execl(kCraned.c_str(), "craned", "--config", config.c_str(), "--clock", "sim", "--duration",
            "86400", "--no-dds", static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~Craned() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  /// SIGTERM, then the exit code (bounded: SIGKILL after 20 s, -1).
  int stop() {
    ::kill(pid_, SIGTERM);
    return wait(std::chrono::seconds(20));
  }
  /// The exit code once it has exited within `timeout`, else -1.
  int wait(std::chrono::seconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
};

/// Scrapes until `done` holds for the parsed text (every 100 ms, at most
/// `timeout`); the last exposition.
Exposition scrape_until(int port, const std::function<bool(const Exposition&)>& done,
                        std::chrono::seconds timeout = std::chrono::seconds(30)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  Exposition last;
  while (std::chrono::steady_clock::now() < end) {
    if (const auto text = scrape(port)) {
      last = parse_exposition(*text);
      if (done(last)) return last;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ADD_FAILURE() << "the condition never held within " << timeout.count() << " s";
  return last;
}

double value_or(const Exposition& e, const std::string& series, double fallback) {
  const auto it = e.samples.find(series);
  return it == e.samples.end() ? fallback : it->second;
}

ConfigFixture with_metrics(int port) {
  ConfigFixture f;
  f.root()["metrics"]["enabled"] = true;
  f.root()["metrics"]["listen"] = "127.0.0.1:" + std::to_string(port);
  return f;
}

// The demo (GOTO 1.8 m, a person ahead): the scrape shows the braking
// decision for the obstacle and HOLDING; the cycles grow between two scrapes.
TEST(MetricsEndpoint, AScrapeOfTheDemoShowsTheBrakingDecisionHoldingAndGrowingCycles) {
  const int port = free_port();
  ConfigFixture f = with_metrics(port);
  const std::string log = f.dir().file("craned.log");
  Craned craned(f.write(), log);
  const Exposition held = scrape_until(port, [](const Exposition& e) {
    return value_or(e, "craned_brake_decisions_total{reason=\"obstacle\"}", 0) >= 1 &&
           value_or(e, "craned_mode{mode=\"HOLDING\"}", 0) == 1;
  });
  EXPECT_EQ(held.at("craned_brake_decisions_total{reason=\"obstacle\"}"), 1.0);
  EXPECT_EQ(held.at("craned_mode{mode=\"MOVING\"}"), 0.0);
  EXPECT_GE(held.at("craned_events_total{kind=\"BRAKE_DECISION\"}"), 1.0);
  EXPECT_EQ(held.at("craned_faults_total{cause=\"swing_stale\"}"), 0.0);
  EXPECT_EQ(held.at(std::string("craned_build_info{git_describe=\"") + version::git_describe() +
                    "\",version=\"" + version::project_version() + "\"}"),
            1.0);
  EXPECT_GT(held.at("craned_cycle_execution_seconds_count"), 0.0);
  EXPECT_GT(held.at("craned_cycle_execution_seconds_sum"), 0.0);
  const double first = held.at("craned_cycles_total");
  EXPECT_GT(first, 0.0);
  const Exposition later = scrape_until(
      port, [&](const Exposition& e) { return value_or(e, "craned_cycles_total", 0) > first; });
  EXPECT_GT(later.at("craned_cycles_total"), first);
  EXPECT_EQ(craned.stop(), 0) << read_file(log);
  EXPECT_THAT(read_file(log), HasSubstr("metrics: Prometheus endpoint on http://127.0.0.1:" +
                                        std::to_string(port) + "/metrics"));
}

// The encoder delivers every sample later than its max_age_s: each cycle's
// sample is stale, the stream trips, the loop latches FAULT; the scrape shows
// the stale samples of that stream and the fault by its cause.
TEST(MetricsEndpoint, AStaleEncoderShowsItsStaleSamplesAndTheFaultByCause) {
  const int port = free_port();
  ConfigFixture f = with_metrics(port);
  f.root()["drivers"]["swing_sensor"]["parameters"]["latency_s"] = 0.2;  // > max_age_s 0.03
  const std::string log = f.dir().file("craned.log");
  Craned craned(f.write(), log);
  const Exposition e = scrape_until(port, [](const Exposition& x) {
    return value_or(x, "craned_faults_total{cause=\"swing_stale\"}", 0) >= 1 &&
           value_or(x, "craned_mode{mode=\"FAULT\"}", 0) == 1;
  });
  EXPECT_GT(e.at("craned_stale_samples_total{stream=\"swing_sensor\"}"), 3.0);
  EXPECT_EQ(e.at("craned_stale_samples_total{stream=\"trolley_drive\"}"), 0.0);
  EXPECT_EQ(e.at("craned_fault_input{cause=\"swing_stale\"}"), 1.0);
  EXPECT_EQ(e.at("craned_faults_total{cause=\"drive_stale\"}"), 0.0);
  // A simulated run that ends latched in FAULT exits 5 (craned's contract).
  EXPECT_EQ(craned.stop(), 5) << read_file(log);
}

// The port is taken: craned refuses to start (exit 1), naming the address
// and the reason, before anything moved (no cycle ran). --check-config does
// not bind and still passes.
TEST(MetricsEndpoint, APortInUseIsAStartUpErrorNamingTheAddress) {
  Listener taken(true);
  ConfigFixture f = with_metrics(taken.port);
  const std::string config = f.write();
  const std::string log = f.dir().file("craned.log");
  Craned craned(config, log);
  EXPECT_EQ(craned.wait(std::chrono::seconds(30)), 1) << read_file(log);
  const std::string out = read_file(log);
  const std::string address = "127.0.0.1:" + std::to_string(taken.port);
  EXPECT_THAT(out, HasSubstr("metrics.listen " + address +
                             ": cannot serve /metrics: "
                             "Address already in use; not starting (exit 1)"));
  EXPECT_THAT(out, ::testing::Not(HasSubstr("control loop running")));
  EXPECT_THAT(out, ::testing::Not(HasSubstr("drivers.trolley_drive: active")));
  const std::string check =
      "timeout 60 " + kCraned + " --check-config " + config + " >/dev/null 2>&1";
  EXPECT_EQ(std::system(check.c_str()), 0);
}

}  // namespace
}  // namespace craned::daemon
