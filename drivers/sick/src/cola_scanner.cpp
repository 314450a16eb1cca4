// The sick_cola RangeScanner: TCP client, I/O thread, RT hand-off.
// See cola_scanner.hpp for the threading and the parameters.
#include "craned/drivers/sick/cola_scanner.hpp"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <span>
#include <stdexcept>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/parameter_reader.hpp"
#include "craned/drivers/sick/factory.hpp"

namespace craned::drivers::sick {

namespace {

TimeNs mono_now() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int ms_until(TimeNs deadline, TimeNs now, int cap_ms) {
  if (deadline <= now) return 0;
  const TimeNs ms = (deadline - now + 999'999) / 1'000'000;
  return ms > cap_ms ? cap_ms : static_cast<int>(ms);
}

std::string errno_text(int err) {
  return std::strerror(err);
}

/// Connects without blocking longer than `timeout_ns`; the stop eventfd cuts
/// the wait short. Returns the socket (non-blocking) or -1 and sets `error`.
int connect_with_timeout(const std::string& host, int port, TimeNs timeout_ns, int stop_fd,
                         std::string& error) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = ::getaddrinfo(host.c_str(), service.c_str(), &hints, &found); rc != 0) {
    error = "cannot resolve " + host + ": " + ::gai_strerror(rc);
    return -1;
  }
  int fd = -1;
  error = "no address for " + host;
  for (addrinfo* a = found; a != nullptr; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      error = "socket: " + errno_text(errno);
      continue;
    }
    int rc = ::connect(fd, a->ai_addr, a->ai_addrlen);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd fds[2] = {{fd, POLLOUT, 0}, {stop_fd, POLLIN, 0}};
      const TimeNs deadline = mono_now() + timeout_ns;
      rc = -1;
      errno = ETIMEDOUT;
      for (;;) {
        const int n = ::poll(fds, 2, ms_until(deadline, mono_now(), 1000));
        if (n < 0 && errno == EINTR) continue;
        if (fds[1].revents != 0) {
          errno = ECANCELED;
          break;
        }
        if (n > 0 && fds[0].revents != 0) {
          int so_error = 0;
          socklen_t len = sizeof so_error;
          ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &so_error, &len);
          errno = so_error;
          rc = so_error == 0 ? 0 : -1;
          break;
        }
        if (mono_now() >= deadline) {
          errno = ETIMEDOUT;
          break;
        }
      }
    }
    if (rc == 0) break;
    error = "connect to " + host + ":" + service + ": " + errno_text(errno);
    ::close(fd);
    fd = -1;
  }
  ::freeaddrinfo(found);
  if (fd >= 0) {
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  }
  return fd;
}

/// Sends one telegram (STX payload ETX), waiting at most `timeout_ns` for room.
bool send_telegram(int fd, std::string_view payload, TimeNs timeout_ns, std::string& error) {
  std::string frame;
  frame.reserve(payload.size() + 2);
  frame.push_back(kStx);
  frame.append(payload);
  frame.push_back(kEtx);
  std::size_t sent = 0;
  const TimeNs deadline = mono_now() + timeout_ns;
  while (sent < frame.size()) {
    const ssize_t n = ::send(fd, frame.data() + sent, frame.size() - sent, MSG_NOSIGNAL);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      error = "send: " + errno_text(errno);
      return false;
    }
    if (mono_now() >= deadline) {
      error = "send: timeout";
      return false;
    }
    pollfd p{fd, POLLOUT, 0};
    ::poll(&p, 1, ms_until(deadline, mono_now(), 100));
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------
// Configuration

ColaScannerConfig ColaScannerConfig::read(config::MapReader& p) {
  using config::Range;
  ColaScannerConfig c;
  c.host = p.string("host");
  if (c.host.empty()) p.fail("host", "must not be empty, got \"\"");
  c.port = static_cast<int>(p.integer_or("port", c.port, 1, 65535));
  c.connect_timeout_s =
      p.number_or("connect_timeout_s", c.connect_timeout_s, Range::open_closed(0, 60));
  c.reply_timeout_s = p.number_or("reply_timeout_s", c.reply_timeout_s, Range::open_closed(0, 60));
  c.ready_timeout_s = p.number_or("ready_timeout_s", c.ready_timeout_s, Range::open_closed(0, 600));
  c.reconnect_min_s = p.number_or("reconnect_min_s", c.reconnect_min_s, Range::open_closed(0, 60));
  c.reconnect_max_s = p.number_or("reconnect_max_s", c.reconnect_max_s, Range::open_closed(0, 600));
  if (c.reconnect_max_s < c.reconnect_min_s) {
    p.fail("reconnect_max_s", fmt::format("must be >= reconnect_min_s ({}), got {}",
                                          c.reconnect_min_s, c.reconnect_max_s));
  }
  c.stale_after_s = p.number_or("stale_after_s", c.stale_after_s, Range::open_closed(0, 10));
  c.silence_reconnect_s =
      p.number_or("silence_reconnect_s", c.silence_reconnect_s, Range::open_closed(0, 600));
  if (c.silence_reconnect_s <= c.stale_after_s) {
    p.fail("silence_reconnect_s", fmt::format("must be > stale_after_s ({}), got {}",
                                              c.stale_after_s, c.silence_reconnect_s));
  }
  c.activate_timeout_s =
      p.number_or("activate_timeout_s", c.activate_timeout_s, Range::open_closed(0, 600));
  c.range_min_m = p.number_or("range_min_m", c.range_min_m, Range::non_negative());
  c.range_max_m = p.number_or("range_max_m", c.range_max_m, Range::open_closed(0, 1000));
  if (c.range_max_m <= c.range_min_m) {
    p.fail("range_max_m",
           fmt::format("must be > range_min_m ({}), got {}", c.range_min_m, c.range_max_m));
  }
  c.x_axis_angle_deg =
      p.number_or("x_axis_angle_deg", c.x_axis_angle_deg, Range::closed(-360, 360));
  c.expected_angle_step_deg =
      p.number_or("expected_angle_step_deg", c.expected_angle_step_deg, Range::closed(0, 10));
  c.expected_fov_deg = p.number_or("expected_fov_deg", c.expected_fov_deg, Range::closed(0, 360));
  p.finish();
  return c;
}

// ---------------------------------------------------------------------------
// Lifecycle

ColaScanner::ColaScanner() : framer_(kDefaultMaxTelegramBytes) {
  stop_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
}

ColaScanner::~ColaScanner() {
  deactivate(0);
  if (stop_fd_ >= 0) ::close(stop_fd_);
}

void ColaScanner::configure(const DriverParameters& parameters) {
  config::MapReader params = read_parameters(parameters);
  // The I/O thread reads the configuration: it may change only while inactive.
  if (io_thread_.joinable()) throw std::logic_error("sick_cola: configure() while active");
  config_ = ColaScannerConfig::read(params);
  parse_options_.x_axis_angle_deg = config_.x_axis_angle_deg;
  stale_ = StaleMonitor(from_seconds(config_.stale_after_s));
  backoff_ = ReconnectBackoff(from_seconds(config_.reconnect_min_s),
                              from_seconds(config_.reconnect_max_s));
  configured_ = true;
}

Result ColaScanner::activate(TimeNs /*now*/) {
  if (!configured_) return Result::failure("sick_cola: activate() before configure()");
  if (stop_fd_ < 0) return Result::failure("sick_cola: eventfd: " + errno_text(errno));
  if (io_thread_.joinable()) return Result::success();
  std::uint64_t drain = 0;
  while (::read(stop_fd_, &drain, sizeof drain) > 0) {
  }
  stop_ = false;
  const std::uint64_t scans_before = counters_.scans.load();
  io_thread_ = std::thread([this] { io_main(); });

  const TimeNs deadline = mono_now() + from_seconds(config_.activate_timeout_s);
  while (counters_.scans.load() == scans_before) {
    if (mono_now() >= deadline) {
      const std::string why = stats().last_error;
      deactivate(0);
      return Result::failure("sick_cola: no scan from " + config_.host + ":" +
                             std::to_string(config_.port) + " within " +
                             std::to_string(config_.activate_timeout_s) + " s" +
                             (why.empty() ? "" : " (" + why + ")"));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return Result::success();
}

void ColaScanner::deactivate(TimeNs /*now*/) {
  if (!io_thread_.joinable()) return;
  stop_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(stop_fd_, &one, sizeof one);
  io_thread_.join();
  counters_.streaming = false;
}

// ---------------------------------------------------------------------------
// RT side

bool ColaScanner::read(TimeNs now, RangeScan& out) {
  if (latest_.consume()) {
    have_scan_ = true;
    stale_.on_new_sample(now);
  }
  const bool stale = stale_.update(now);
  counters_.stale.store(stale, std::memory_order_relaxed);
  counters_.stale_events.store(stale_.stale_events(), std::memory_order_relaxed);
  if (!have_scan_) return false;
  out = latest_.read_slot();
  if (stale) out.header.valid = false;
  return true;
}

ColaScannerStats ColaScanner::stats() const {
  ColaScannerStats s;
  const Counters& c = counters_;
  s.connect_attempts = c.connect_attempts;
  s.connect_failures = c.connect_failures;
  s.startup_failures = c.startup_failures;
  s.sessions = c.sessions;
  s.disconnects = c.disconnects;
  s.scans = c.scans;
  s.bad_status_scans = c.bad_status_scans;
  s.geometry_mismatches = c.geometry_mismatches;
  s.parse_errors = c.parse_errors;
  for (int i = 0; i < kScanErrorCount; ++i) s.parse_errors_by[i] = c.parse_errors_by[i];
  s.lost_telegrams = c.lost_telegrams;
  s.other_telegrams = c.other_telegrams;
  s.framer.frames = c.frames;
  s.framer.junk_bytes = c.junk_bytes;
  s.framer.oversized_frames = c.oversized_frames;
  s.framer.truncated_frames = c.truncated_frames;
  s.partial_reads = c.partial_reads;
  s.stale_events = c.stale_events;
  s.stale = c.stale;
  s.streaming = c.streaming;
  std::lock_guard lock(error_mutex_);
  s.last_error = last_error_;
  return s;
}

// ---------------------------------------------------------------------------
// I/O thread

void ColaScanner::set_error(std::string message) {
  spdlog::warn("sick_cola {}:{}: {}", config_.host, config_.port, message);
  std::lock_guard lock(error_mutex_);
  last_error_ = std::move(message);
}

bool ColaScanner::wait_stop(TimeNs until_mono_ns) {
  while (!stop_) {
    const TimeNs now = mono_now();
    if (now >= until_mono_ns) return false;
    pollfd p{stop_fd_, POLLIN, 0};
    ::poll(&p, 1, ms_until(until_mono_ns, now, 1000));
  }
  return true;
}

void ColaScanner::io_main() {
  while (!stop_) {
    run_session();
    if (stop_) break;
    const TimeNs retry_at = backoff_.on_failure(mono_now());
    if (wait_stop(retry_at)) break;
  }
}

void ColaScanner::run_session() {
  ++counters_.connect_attempts;
  std::string error;
  const int fd = connect_with_timeout(config_.host, config_.port,
                                      from_seconds(config_.connect_timeout_s), stop_fd_, error);
  if (fd < 0) {
    if (!stop_) {
      ++counters_.connect_failures;
      set_error(error);
    }
    return;
  }
  spdlog::info("sick_cola: connected to {}:{}", config_.host, config_.port);

  framer_.reset();
  have_telegram_counter_ = false;
  got_scan_this_session_ = false;
  StartupSequence startup({from_seconds(config_.reply_timeout_s), kNsPerSecond / 2,
                           from_seconds(config_.ready_timeout_s)});
  startup.start(mono_now());
  std::vector<char> rx(16 * 1024);  // once per connection, not per scan
  bool streaming_logged = false;

  while (!stop_) {
    const TimeNs now = mono_now();
    if (!startup.done()) {
      if (const auto request = startup.poll(now)) {
        if (!send_telegram(fd, *request, from_seconds(config_.reply_timeout_s), error)) {
          set_error(error);
          break;
        }
      }
      if (startup.failed()) {
        ++counters_.startup_failures;
        std::string why = std::string("start-up (") + startup.failure() + ")";
        if (const auto code = startup.device_error()) why += " code " + std::to_string(*code);
        set_error(why);
        break;
      }
    } else {
      if (!streaming_logged) {
        streaming_logged = true;
        last_scan_mono_ns_ = now;  // the silence clock starts with streaming
        ++counters_.sessions;
        counters_.streaming = true;
        spdlog::info("sick_cola: {}:{} streaming", config_.host, config_.port);
      }
      if (now - last_scan_mono_ns_ > from_seconds(config_.silence_reconnect_s)) {
        set_error("no scan for " + std::to_string(config_.silence_reconnect_s) +
                  " s: reconnecting");
        break;
      }
    }

    pollfd fds[2] = {{fd, POLLIN, 0}, {stop_fd_, POLLIN, 0}};
    const int n = ::poll(fds, 2, 20);
    if (n < 0 && errno != EINTR) {
      set_error("poll: " + errno_text(errno));
      break;
    }
    if (n <= 0 || fds[1].revents != 0) continue;  // the loop re-checks stop_
    if (fds[0].revents == 0) continue;

    const ssize_t got = ::recv(fd, rx.data(), rx.size(), MSG_DONTWAIT);
    if (got == 0) {
      set_error("connection closed by the device");
      break;
    }
    if (got < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) continue;
      set_error("recv: " + errno_text(errno));
      break;
    }
    const TimeNs received = mono_now();
    framer_.feed(std::span<const char>(rx.data(), static_cast<std::size_t>(got)),
                 [&](std::string_view payload) {
                   if (!startup.done()) {
                     startup.on_telegram(payload, received);
                   } else if (is_scandata(payload)) {
                     on_scan_telegram(payload, received);
                   } else {
                     ++counters_.other_telegrams;
                   }
                 });
    if (framer_.in_frame()) ++counters_.partial_reads;
    const FramerStats& f = framer_.stats();
    counters_.frames = f.frames;
    counters_.junk_bytes = f.junk_bytes;
    counters_.oversized_frames = f.oversized_frames;
    counters_.truncated_frames = f.truncated_frames;
  }
  ::close(fd);
  counters_.streaming = false;
  ++counters_.disconnects;
}

void ColaScanner::on_scan_telegram(std::string_view payload, TimeNs now) {
  RangeScan& scan = latest_.write_slot();
  ScanTelegram meta;
  const ScanParseError err = parse_scandata(payload, parse_options_, meta, scan);
  if (err) {
    const std::uint64_t errors = ++counters_.parse_errors;
    ++counters_.parse_errors_by[static_cast<int>(err.code)];
    std::string why =
        std::string("scan discarded: ") + to_string(err.code) + " (" + err.field + ")";
    if (errors == 1 || errors % 100 == 0) {  // a broken stream would log at the scan rate
      set_error(std::move(why));
    } else {
      std::lock_guard lock(error_mutex_);
      last_error_ = std::move(why);
    }
    return;
  }
  if (have_telegram_counter_ && meta.telegram_counter != last_telegram_counter_ + 1) {
    const std::uint32_t gap = meta.telegram_counter - last_telegram_counter_ - 1;
    if (gap < 1'000'000) counters_.lost_telegrams += gap;  // else: the device restarted
  }
  have_telegram_counter_ = true;
  last_telegram_counter_ = meta.telegram_counter;

  if (!meta.status_ok()) ++counters_.bad_status_scans;
  const double step_deg = meta.angle_step_e4deg * 1e-4;
  bool geometry_ok = true;
  if (config_.expected_angle_step_deg > 0.0 &&
      std::abs(step_deg - config_.expected_angle_step_deg) > 0.5e-4) {
    geometry_ok = false;
  }
  if (config_.expected_fov_deg > 0.0 &&
      std::abs((meta.count - 1) * step_deg - config_.expected_fov_deg) > step_deg / 2) {
    geometry_ok = false;
  }
  if (!geometry_ok) ++counters_.geometry_mismatches;

  scan.header.valid = scan.header.valid && geometry_ok;
  scan.header.stamp_ns = now;
  scan.header.sequence = next_sequence_++;
  scan.range_min_m = static_cast<float>(config_.range_min_m);
  scan.range_max_m = static_cast<float>(config_.range_max_m);
  latest_.publish();
  ++counters_.scans;
  last_scan_mono_ns_ = now;
  if (!got_scan_this_session_) {
    got_scan_this_session_ = true;
    backoff_.on_success();
  }
}

std::unique_ptr<craned::drivers::RangeScanner> make_sick_cola_scanner() {
  return std::make_unique<ColaScanner>();
}

}  // namespace craned::drivers::sick
