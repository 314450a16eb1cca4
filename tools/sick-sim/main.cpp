// sick-sim: a SICK LMS1xx stand-in on 127.0.0.1 speaking CoLa A (ASCII).
// It answers the start-up sequence (SetAccessMode, LMCstartmeas, STlms, Run,
// sEN LMDscandata) and then streams `sSN LMDscandata` telegrams of a small
// simulated world at the scan frequency. Switches inject the faults the
// sick_cola driver must survive: split telegrams, garbage between telegrams,
// silence, disconnects, bad device status, wrong counts.
//
//   sick-sim --port 0 --person 3,0          # prints {"event":"listening","port":N}
//   sick-sim --world world.yaml --split 6 --garbage 20 --disconnect-every 50
//   sick-sim --craned-world config/craned.yaml --follow-udp 17000
//
// The world is craned's one world schema (craned/world/world_layout.hpp),
// ray-cast by the same code as the sim drivers' SimWorld. --world reads a
// sick-sim world file (`scanner:` and `world:`, example-world.yaml);
// --craned-world adds the `world:` of a craned configuration (or of a
// scenario), so that the lidar sees exactly the obstacles the sim drivers
// see, and, when that file has drivers.range_scanners[i].mount, puts the scanner
// at that mount on the trolley. --follow-udp moves the scanner with the
// trolley: crane-drive-sim --state-udp PORT sends the plant's state every
// millisecond, and each scan is cast from x = trolley x + the pose's x
// (prints {"event":"following",...} on the first state received).
//
// --replay FILE.mcap serves a recording's scans instead of a simulated world:
// every foxglove.LaserScan message of the file (--replay-topic when it has
// several such channels), in log-time order, at the recorded pace (the log
// time gaps, divided by --replay-rate; --frequency-hz: a fixed period
// instead). The replay starts when the client enables the stream (and
// pauses while it is off); a poll (sRN LMDscandata) is answered with the next
// scan. After the last scan it prints {"event":"replay-end","scans":N} and
// sends no more (--replay-loop: starts again). The fault switches apply.
// Ranges go out in whole mm (replay.hpp).
//
//   sick-sim --port 0 --replay run.mcap --replay-topic /scan
//
// One client at a time; after a disconnect the next connection is accepted.
// Single-threaded: poll() on the sockets, a monotonic clock for the scan timer.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <functional>
#include <numbers>
#include <optional>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/sick/cola.hpp"
#include "craned/drivers/sim/world.hpp"
#include "craned/json/json.hpp"
#include "craned/tools/cli.hpp"
#include "replay.hpp"
#include "sim_world.hpp"

namespace {

/// One event line on stdout (craned_json, compact).
void print_line(const craned::json::Json& j) {
  std::printf("%s\n", craned::json::dump_compact(j).c_str());
}

}  // namespace

namespace {

using craned::drivers::sick::Framer;
using craned::drivers::sick::kEtx;
using craned::drivers::sick::kStx;
using craned::drivers::sick::Tokens;
using craned::sicksim::World;
using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_quit = 0;
void on_signal(int) {
  g_quit = 1;
}

constexpr double kDegToRad = std::numbers::pi / 180.0;

struct Options {
  int port = 2111;
  bool verbose = false;
  double duration_s = 0.0;
  unsigned seed = 1;
  int ready_after_polls = 0;
  int split_pieces = 0;
  int garbage_bytes = 0;
  int silence_after = 0;
  double silence_s = 0.0;
  int disconnect_every = 0;
  int bad_status_every = 0;
  int wrong_count_every = 0;
  int follow_udp_port = 0;
};

/// Answers a poll (sRN LMDscandata) in --replay mode: the payload of the
/// next recorded scan, sent as "sRA", with this telegram counter.
using PollAnswer = std::function<std::string(std::uint32_t telegram_counter)>;

/// The newest trolley position sent by crane-drive-sim --state-udp (text
/// "x v theta theta_dot"); drains the socket.
bool read_trolley_x(int fd, double& x_m) {
  bool got = false;
  char buf[256];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf - 1, MSG_DONTWAIT);
    if (n <= 0) break;
    buf[n] = '\0';
    double x = 0.0;
    if (std::sscanf(buf, "%lf", &x) == 1 && std::isfinite(x)) {
      x_m = x;
      got = true;
    }
  }
  return got;
}

std::vector<double> split_numbers(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw CLI::ValidationError(what, "not a number: '" + item + "' in '" + text + "'");
    }
  }
  return out;
}

/// A circle obstacle of craned's world schema, present from t = 0.
craned::world::Obstacle circle(double x_m, double y_m, double radius_m, double vx_mps = 0.0,
                               double vy_mps = 0.0) {
  craned::world::Obstacle o;
  o.shape = craned::world::Obstacle::Shape::kCircle;
  o.x_m = x_m;
  o.y_m = y_m;
  o.width_m = o.length_m = 2.0 * radius_m;
  o.vx_mps = vx_mps;
  o.vy_mps = vy_mps;
  return o;
}

/// One client connection and the protocol state on it.
class Session {
 public:
  Session(int fd, const Options& options, std::mt19937& rng, PollAnswer poll_answer = nullptr)
      : fd_(fd), options_(options), rng_(rng), poll_answer_(std::move(poll_answer)) {}
  ~Session() { ::close(fd_); }
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  int fd() const { return fd_; }
  bool streaming() const { return streaming_; }
  bool ok() const { return ok_; }
  int telegrams_sent() const { return telegrams_; }

  /// Reads what the client sent and answers it; false when the client left.
  bool service(const World& world, std::uint64_t scan_index, std::uint32_t& telegram_counter) {
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0) return false;
    if (n < 0) return errno == EAGAIN || errno == EINTR;
    framer_.feed(
        std::span<const char>(buf, static_cast<std::size_t>(n)),
        [&](std::string_view request) { answer(request, world, scan_index, telegram_counter); });
    return ok_;
  }

  /// Sends one scan telegram with the configured faults.
  void send_scan(const std::string& payload) {
    if (options_.garbage_bytes > 0) {
      std::uniform_int_distribution<int> byte(0, 255);
      std::string junk;
      while (static_cast<int>(junk.size()) < options_.garbage_bytes) {
        const char c = static_cast<char>(byte(rng_));
        if (c != kStx) junk.push_back(c);
      }
      send_raw(junk);
    }
    const std::string frame = std::string(1, kStx) + payload + std::string(1, kEtx);
    if (options_.split_pieces > 1) {
      // Random cut points; a short pause after each piece so that the client
      // really reads a partial telegram.
      std::uniform_int_distribution<std::size_t> pick(1, frame.size() - 1);
      std::vector<std::size_t> cuts;
      for (int i = 1; i < options_.split_pieces; ++i) cuts.push_back(pick(rng_));
      std::sort(cuts.begin(), cuts.end());
      cuts.push_back(frame.size());
      std::size_t from = 0;
      for (const std::size_t to : cuts) {
        if (to <= from) continue;
        send_raw(std::string_view(frame).substr(from, to - from));
        from = to;
        if (to != frame.size()) std::this_thread::sleep_for(std::chrono::microseconds(500));
      }
    } else {
      send_raw(frame);
    }
    ++telegrams_;
  }

 private:
  void send_telegram(const std::string& payload) {
    send_raw(std::string(1, kStx) + payload + std::string(1, kEtx));
  }

  void send_raw(std::string_view bytes) {
    std::size_t sent = 0;
    while (ok_ && sent < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        ok_ = false;  // the client is gone or stuck (SO_SNDTIMEO)
        return;
      }
      sent += static_cast<std::size_t>(n);
    }
  }

  void answer(std::string_view request, const World& world, std::uint64_t scan_index,
              std::uint32_t& telegram_counter) {
    Tokens t(request);
    const std::string type(t.next().value_or(""));
    const std::string name(t.next().value_or(""));
    const std::string arg1(t.next().value_or(""));
    const std::string arg2(t.next().value_or(""));
    if (options_.verbose)
      std::fprintf(stderr, "sick-sim: <- %.*s\n", static_cast<int>(request.size()), request.data());
    if (type == "sMN" && name == "SetAccessMode") {
      send_telegram(arg1 == "03" && arg2 == "F4724744" ? "sAN SetAccessMode 1"
                                                       : "sAN SetAccessMode 0");
    } else if (type == "sMN" && name == "LMCstartmeas") {
      send_telegram("sAN LMCstartmeas 0");
    } else if (type == "sMN" && name == "LMCstopmeas") {
      send_telegram("sAN LMCstopmeas 0");
    } else if (type == "sRN" && name == "STlms") {
      const bool ready = ready_polls_++ >= options_.ready_after_polls;
      send_telegram(std::string("sRA STlms ") + (ready ? "7" : "3") +
                    " 0 8 00:00:00 8 01.01.2026 0 0 0");
    } else if (type == "sMN" && name == "Run") {
      send_telegram("sAN Run 1");
    } else if (type == "sEN" && name == "LMDscandata") {
      streaming_ = arg1 == "1";
      send_telegram(std::string("sEA LMDscandata ") + (streaming_ ? "1" : "0"));
    } else if (type == "sRN" && name == "LMDscandata" && poll_answer_) {
      send_telegram(poll_answer_(++telegram_counter));
    } else if (type == "sRN" && name == "LMDscandata") {
      std::mt19937 rng(static_cast<unsigned>(scan_index));
      const auto ranges = craned::sicksim::simulate_ranges_mm(world, scan_index, rng);
      send_telegram(craned::sicksim::encode_scandata(
          world, ranges, ++telegram_counter, static_cast<std::uint32_t>(scan_index), 0, {}, "sRA"));
    } else {
      send_telegram("sFA 2");  // unknown method
    }
  }

  int fd_;
  const Options& options_;
  std::mt19937& rng_;
  PollAnswer poll_answer_;
  Framer framer_{4096};
  bool streaming_ = false;
  bool ok_ = true;
  int ready_polls_ = 0;
  int telegrams_ = 0;
};

int listen_on(int port, int& bound_port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 4) != 0) {
    ::close(fd);
    return -1;
  }
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  bound_port = ntohs(addr.sin_port);
  return fd;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"SICK LMS1xx simulator (CoLa A over TCP on 127.0.0.1)"};
  Options o;
  World world;
  std::string world_file, pose;
  std::vector<std::string> persons, circles;
  double frequency_hz = 25.0, resolution_deg = 0.5, fov_deg = 270.0, range_max_m = 20.0;
  double noise_m = 0.0, missing = 0.0;
  bool rssi = false;
  std::string craned_world_file;
  double trolley_x_m = 0.0;  // the trolley, on which the scanner rides with --follow-udp
  std::optional<craned::sicksim::Replay> replay;
  app.add_option("--craned-world", craned_world_file,
                 "add the obstacles and walls of this craned configuration's world: section, and "
                 "mount the scanner at its drivers.range_scanners[i].mount")
      ->check(CLI::ExistingFile);
  app.add_option("--follow-udp", o.follow_udp_port,
                 "move the scanner with the trolley x received on UDP 127.0.0.1:PORT "
                 "(crane-drive-sim --state-udp)")
      ->check(CLI::Range(1, 65535));
  app.add_option("--port", o.port, "TCP port (0: pick a free one)")->check(CLI::Range(0, 65535));
  app.add_option("--world", world_file,
                 "YAML file: scanner: {...}, world: {hall, obstacles} (craned's world schema)")
      ->check(CLI::ExistingFile);
  app.add_option("--person", persons, "a person (circle of 0.25 m) at X,Y m; repeatable");
  app.add_option("--circle", circles, "a circle X,Y,R[,VX,VY] (m, m/s); repeatable");
  app.add_option("--pose", pose,
                 "scanner pose X,Y,YAW_DEG in the world (on the trolley with --follow-udp)");
  app.add_option("--frequency-hz", frequency_hz, "scan frequency")->check(CLI::Range(0.1, 100.0));
  app.add_option("--resolution-deg", resolution_deg, "angular step")->check(CLI::Range(0.01, 10.0));
  app.add_option("--fov-deg", fov_deg, "field of view, centred on the x axis")
      ->check(CLI::Range(1.0, 360.0));
  app.add_option("--range-max-m", range_max_m, "no echo beyond")->check(CLI::PositiveNumber);
  app.add_option("--noise-m", noise_m, "range noise, standard deviation")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--missing", missing, "probability that a return is missing")
      ->check(CLI::Range(0.0, 1.0));
  app.add_flag("--rssi", rssi, "append an RSSI1 channel");
  app.add_option("--seed", o.seed, "random seed (noise, missing returns, faults)");
  app.add_option("--ready-after", o.ready_after_polls,
                 "answer STlms 3 (not ready) to the first N polls")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--split", o.split_pieces, "send each telegram in N random pieces")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--garbage", o.garbage_bytes, "N random bytes before every telegram")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--silence-after", o.silence_after, "after N telegrams stop sending (once)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--silence-s", o.silence_s, "how long the silence lasts")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--disconnect-every", o.disconnect_every, "close the connection every N telegrams")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--bad-status-every", o.bad_status_every,
                 "device status '0 1' on every N-th telegram (1: all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--wrong-count-every", o.wrong_count_every,
                 "announce count+1 on every N-th telegram")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--duration-s", o.duration_s, "exit after this long (0: run until SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  std::string replay_file, replay_topic;
  double replay_rate = 1.0;
  bool replay_loop = false;
  auto* replay_opt =
      app.add_option("--replay", replay_file,
                     "serve the foxglove.LaserScan messages of this MCAP recording instead of a "
                     "simulated world, at their recorded pace");
  app.add_option("--replay-topic", replay_topic,
                 "the LaserScan topic to serve when the recording has several")
      ->needs(replay_opt);
  app.add_option("--replay-rate", replay_rate, "play the recorded pace this many times faster")
      ->check(CLI::Range(0.01, 100.0))
      ->needs(replay_opt);
  app.add_flag("--replay-loop", replay_loop, "start again after the last scan")->needs(replay_opt);
  for (const char* world_option :
       {"--world", "--craned-world", "--person", "--circle", "--pose", "--follow-udp",
        "--resolution-deg", "--fov-deg", "--range-max-m", "--noise-m", "--missing"}) {
    replay_opt->excludes(world_option);
  }
  app.add_flag("--verbose", o.verbose, "log requests and connections to stderr");
  craned::tools::add_standard_flags(app, "sick-sim",
                                    {{0, "stopped by SIGINT/SIGTERM"},
                                     {1, "cannot listen on the port, or a socket error"},
                                     {2, "bad arguments or world file"}});
  CRANED_TOOL_PARSE(app, argc, argv);

  try {
    if (!world_file.empty()) world = craned::sicksim::load_world_file(world_file);
    if (!craned_world_file.empty()) {
      const craned::sicksim::CranedWorld cw =
          craned::sicksim::add_craned_world(craned_world_file, world);
      trolley_x_m = cw.trolley_x0_m;
      if (cw.has_mount && !pose.empty()) {
        throw CLI::ValidationError("--pose",
                                   "the scanner's pose is " + craned_world_file +
                                       "'s drivers.range_scanners[i].mount; give it once");
      }
    }
    auto& s = world.scanner;
    if (app.count("--frequency-hz")) s.frequency_hz = frequency_hz;
    if (app.count("--resolution-deg")) s.resolution_deg = resolution_deg;
    if (app.count("--fov-deg")) s.fov_deg = fov_deg;
    if (app.count("--range-max-m")) s.range_max_m = range_max_m;
    if (app.count("--noise-m")) s.noise_m = noise_m;
    if (app.count("--missing")) s.missing_probability = missing;
    if (rssi) s.rssi = true;
    if (!pose.empty()) {
      const auto p = split_numbers(pose, "--pose");
      if (p.size() != 3) throw CLI::ValidationError("--pose", "needs X,Y,YAW_DEG");
      s.x_m = p[0];
      s.y_m = p[1];
      s.yaw_rad = p[2] * kDegToRad;
    }
    for (const auto& text : persons) {
      const auto p = split_numbers(text, "--person");
      if (p.size() != 2) throw CLI::ValidationError("--person", "needs X,Y");
      world.layout.obstacles.push_back(circle(p[0], p[1], 0.25));
    }
    for (const auto& text : circles) {
      const auto p = split_numbers(text, "--circle");
      if (p.size() != 3 && p.size() != 5)
        throw CLI::ValidationError("--circle", "needs X,Y,R[,VX,VY]");
      if (!(p[2] > 0)) throw CLI::ValidationError("--circle", "radius must be > 0");
      world.layout.obstacles.push_back(
          circle(p[0], p[1], p[2], p.size() == 5 ? p[3] : 0.0, p.size() == 5 ? p[4] : 0.0));
    }
    if (s.beams() > 1441) throw CLI::ValidationError("--fov-deg", "more than 1441 beams");
    if (!replay_file.empty()) replay = craned::sicksim::load_replay(replay_file, replay_topic);
  } catch (const CLI::Error& e) {
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sick-sim: %s\n", e.what());
    return 2;
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  ::sigaction(SIGTERM, &sa, nullptr);
  ::sigaction(SIGINT, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);

  int port = 0;
  const int listen_fd = listen_on(o.port, port);
  if (listen_fd < 0) {
    std::fprintf(stderr, "sick-sim: cannot listen on 127.0.0.1:%d: %s\n", o.port,
                 std::strerror(errno));
    return 1;
  }
  print_line({{"event", "listening"},
              {"host", "127.0.0.1"},
              {"port", port},
              {"beams", replay ? static_cast<int>(replay->scans.front().ranges_mm.size())
                               : world.scanner.beams()}});
  if (replay) {
    print_line({{"event", "replay"},
                {"file", replay_file},
                {"topic", replay->topic},
                {"scans", replay->scans.size()}});
  }
  std::fflush(stdout);

  int follow_fd = -1;
  if (o.follow_udp_port > 0) {
    follow_fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(o.follow_udp_port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (follow_fd < 0 || ::bind(follow_fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      std::fprintf(stderr, "sick-sim: cannot bind UDP 127.0.0.1:%d: %s\n", o.follow_udp_port,
                   std::strerror(errno));
      return 1;
    }
  }
  const double base_x_m = world.scanner.x_m;
  world.scanner.x_m = base_x_m + trolley_x_m;
  bool following = false;

  std::mt19937 rng(o.seed);
  std::optional<Session> client;
  auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / world.scanner.frequency_hz));
  const auto started = Clock::now();
  auto next_scan = started + period;
  auto silence_until = started;
  bool silence_done = false;
  std::uint64_t scan_index = 0;
  std::uint32_t telegram_counter = 0;
  std::uint64_t telegrams_total = 0;

  // --replay: the next recorded scan, when it is due (unset while no client
  // streams), and whether the end was announced.
  std::size_t replay_next = 0;
  Clock::time_point replay_due{};
  bool replay_running = false;
  bool replay_ended = false;
  const bool fixed_pace = app.count("--frequency-hz") > 0;
  // The faults of the next telegram (--bad-status-every, --wrong-count-every).
  const auto next_faults = [&] {
    craned::sicksim::TelegramFaults faults;
    const std::uint64_t k = telegrams_total + 1;
    faults.bad_status =
        o.bad_status_every > 0 && k % static_cast<std::uint64_t>(o.bad_status_every) == 0;
    faults.count_error =
        o.wrong_count_every > 0 && k % static_cast<std::uint64_t>(o.wrong_count_every) == 0;
    return faults;
  };
  const auto replay_payload = [&](std::uint32_t counter, const char* type) {
    if (replay_next >= replay->scans.size()) {
      if (!replay_loop) return std::string();
      replay_next = 0;
    }
    const auto& scan = replay->scans[replay_next];
    const craned::sicksim::TelegramFaults faults = next_faults();
    const auto time_us =
        static_cast<std::uint32_t>((scan.log_time_ns - replay->scans.front().log_time_ns) / 1000);
    ++replay_next;
    return craned::sicksim::encode_scandata(scan.geometry, scan.ranges_mm, counter,
                                            static_cast<std::uint32_t>(replay_next), time_us,
                                            faults, type);
  };
  // The wait after scan `i` (just sent) before the next one.
  const auto replay_gap = [&](std::size_t i) -> Clock::duration {
    const auto& scans = replay->scans;
    if (fixed_pace || i + 1 >= scans.size()) return period;
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
        1e-9 * static_cast<double>(scans[i + 1].log_time_ns - scans[i].log_time_ns) / replay_rate));
  };
  const auto announce_end = [&] {
    if (replay_ended) return;
    replay_ended = true;
    print_line({{"event", "replay-end"}, {"scans", replay->scans.size()}});
    std::fflush(stdout);
  };
  const PollAnswer poll_answer = replay ? PollAnswer([&](std::uint32_t counter) {
    std::string p = replay_payload(counter, "sRA");
    if (p.empty()) announce_end();
    return p.empty() ? std::string("sFA 2") : p;  // nothing left to send
  })
                                        : PollAnswer();
  if (replay) {
    const double mean_hz = replay->scans.front().geometry.frequency_hz;
    if (!fixed_pace) {
      period = std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(1.0 / (mean_hz * replay_rate)));
    }
  }

  while (!g_quit) {
    const auto now = Clock::now();
    if (o.duration_s > 0 && now - started > std::chrono::duration<double>(o.duration_s)) break;

    pollfd fds[2] = {{listen_fd, static_cast<short>(client ? 0 : POLLIN), 0},
                     {client ? client->fd() : -1, POLLIN, 0}};
    const auto wait = std::chrono::ceil<std::chrono::milliseconds>(next_scan - now).count();
    ::poll(fds, 2, static_cast<int>(std::clamp<long long>(wait, 0, 100)));

    if (!client && (fds[0].revents & POLLIN)) {
      const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_CLOEXEC);
      if (fd >= 0) {
        const int one = 1;
        ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        timeval tv{2, 0};
        ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
        client.emplace(fd, o, rng, poll_answer);
        if (o.verbose) std::fprintf(stderr, "sick-sim: client connected\n");
      }
    }
    if (client && (fds[1].revents != 0) && !client->service(world, scan_index, telegram_counter)) {
      if (o.verbose) std::fprintf(stderr, "sick-sim: client left\n");
      client.reset();
    }

    if (replay) {
      // The recording's clock runs while the client streams.
      if (!client || !client->streaming()) {
        replay_running = false;
        next_scan = Clock::now() + std::chrono::milliseconds(100);
        continue;
      }
      if (!replay_running) {
        replay_running = true;
        replay_due = Clock::now();
      }
      next_scan = replay_due;
      if (Clock::now() < replay_due) continue;
      if (Clock::now() < silence_until) continue;
      const std::size_t index = replay_next;
      const std::string payload = replay_payload(++telegram_counter, "sSN");
      if (payload.empty()) {
        --telegram_counter;
        announce_end();
        replay_due = Clock::now() + std::chrono::hours(24);
        continue;
      }
      replay_due += replay_gap(index % replay->scans.size());
      client->send_scan(payload);
    } else {
      if (Clock::now() < next_scan) continue;
      // One scan period passed: the scanner measured, whether anyone listens or not.
      next_scan += period;
      if (next_scan < Clock::now()) next_scan = Clock::now() + period;  // re-sync after a stall
      ++scan_index;
      if (follow_fd >= 0 && read_trolley_x(follow_fd, trolley_x_m)) {
        world.scanner.x_m = base_x_m + trolley_x_m;
        if (!following) {
          following = true;
          print_line({{"event", "following"},
                      {"udp_port", o.follow_udp_port},
                      {"x_m", craned::json::number(trolley_x_m)}});
          std::fflush(stdout);
        }
      }
      if (!client || !client->streaming()) continue;
      if (Clock::now() < silence_until) continue;

      const craned::sicksim::TelegramFaults faults = next_faults();
      const auto ranges = craned::sicksim::simulate_ranges_mm(world, scan_index, rng);
      const auto time_us = static_cast<std::uint32_t>(
          std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - started).count());
      client->send_scan(craned::sicksim::encode_scandata(world, ranges, ++telegram_counter,
                                                         static_cast<std::uint32_t>(scan_index),
                                                         time_us, faults));
    }
    ++telegrams_total;
    if (!client->ok()) {
      client.reset();
      continue;
    }
    if (o.silence_after > 0 && !silence_done &&
        telegrams_total == static_cast<std::uint64_t>(o.silence_after)) {
      silence_done = true;
      silence_until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                         std::chrono::duration<double>(o.silence_s));
      if (o.verbose) std::fprintf(stderr, "sick-sim: silent for %.3f s\n", o.silence_s);
    }
    if (o.disconnect_every > 0 && client->telegrams_sent() % o.disconnect_every == 0) {
      if (o.verbose) std::fprintf(stderr, "sick-sim: disconnecting\n");
      client.reset();
    }
  }
  client.reset();
  ::close(listen_fd);
  if (follow_fd >= 0) {
    print_line({{"event", "exit"},
                {"scanner_x_m", craned::json::number(world.scanner.x_m)},
                {"following", following}});
    ::close(follow_fd);
  }
  return 0;
}
