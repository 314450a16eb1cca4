#include "craned/drivers/canopen/can_log.hpp"

#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace craned::drivers::canopen {
namespace {

constexpr std::int64_t kNsPerUs = 1000;
constexpr std::int64_t kUsPerS = 1'000'000;
constexpr std::uint32_t kErrMask = 0x1FFFFFFFU;  // CAN_ERR_MASK

std::int64_t realtime_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

[[noreturn]] void bad_line(std::string_view line, std::size_t line_number, const std::string& why) {
  throw std::runtime_error("candump line " + std::to_string(line_number) + ": '" +
                           std::string(line) + "': " + why);
}

}  // namespace

std::string format_candump_line(const CanLogRecord& r, std::string_view iface) {
  const std::int64_t us_total = r.realtime_ns / kNsPerUs;
  char head[40];
  std::snprintf(head, sizeof head, "(%010lld.%06lld) ", static_cast<long long>(us_total / kUsPerS),
                static_cast<long long>(us_total % kUsPerS));
  std::string out = head;
  out.append(iface);
  out.push_back(' ');
  char id[16];
  if ((r.can_id & kCanErrFlag) != 0) {
    std::snprintf(id, sizeof id, "%08X#",
                  static_cast<unsigned>(r.can_id & (kErrMask | kCanErrFlag)));
  } else if ((r.can_id & kCanEffFlag) != 0) {
    std::snprintf(id, sizeof id, "%08X#", static_cast<unsigned>(r.can_id & kCanEffMask));
  } else {
    std::snprintf(id, sizeof id, "%03X#", static_cast<unsigned>(r.can_id & kCanSffMask));
  }
  out += id;
  const std::size_t len = r.len > kCanMaxDlen ? kCanMaxDlen : r.len;
  if ((r.can_id & kCanRtrFlag) != 0 && (r.can_id & kCanErrFlag) == 0) {
    out.push_back('R');
    if (len > 0) out.push_back(static_cast<char>('0' + len));
    return out;
  }
  static constexpr char kHex[] = "0123456789ABCDEF";
  for (std::size_t i = 0; i < len; ++i) {
    out.push_back(kHex[r.data[i] >> 4]);
    out.push_back(kHex[r.data[i] & 0xF]);
  }
  return out;
}

CandumpLine parse_candump_line(std::string_view line, std::size_t n) {
  std::string_view s = line;
  while (!s.empty() && (is_blank(s.back()) || s.back() == '\r')) s.remove_suffix(1);
  std::size_t i = 0;
  if (s.empty() || s[0] != '(')
    bad_line(line, n, "expected '(' and the time (seconds.microseconds)");
  ++i;
  std::int64_t sec = 0;
  const std::size_t sec_start = i;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
    if (i - sec_start >= 12) bad_line(line, n, "the seconds have more than 12 digits");
    sec = sec * 10 + (s[i] - '0');
    ++i;
  }
  if (i == sec_start || i >= s.size() || s[i] != '.') {
    bad_line(line, n, "the time must be (SECONDS.MICROSECONDS), e.g. (1700000000.123456)");
  }
  ++i;
  std::int64_t usec = 0;
  const std::size_t us_start = i;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') {
    usec = usec * 10 + (s[i] - '0');
    ++i;
  }
  if (i - us_start != 6 || i >= s.size() || s[i] != ')') {
    bad_line(line, n, "the microseconds must be 6 digits followed by ')'");
  }
  ++i;
  if (i >= s.size() || !is_blank(s[i])) bad_line(line, n, "expected a blank after the time");
  while (i < s.size() && is_blank(s[i])) ++i;
  const std::size_t if_start = i;
  while (i < s.size() && !is_blank(s[i])) ++i;
  CandumpLine out;
  out.iface = std::string(s.substr(if_start, i - if_start));
  if (out.iface.empty() || i >= s.size()) bad_line(line, n, "expected the interface and the frame");
  if (out.iface.size() > 15)
    bad_line(line, n, "interface name '" + out.iface + "' is longer than 15 characters");
  while (i < s.size() && is_blank(s[i])) ++i;
  const std::string_view frame = s.substr(i);
  for (char c : frame) {
    if (is_blank(c)) bad_line(line, n, "unexpected text after the frame");
  }
  const std::size_t hash = frame.find('#');
  if (hash == std::string_view::npos) bad_line(line, n, "the frame has no '#' (expected ID#DATA)");
  const std::string_view id_text = frame.substr(0, hash);
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int v = hex_value(c);
    if (v < 0) bad_line(line, n, "the id '" + std::string(id_text) + "' is not hexadecimal");
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  CanLogRecord& r = out.record;
  if (id_text.size() == 3) {
    if (id > kCanSffMask)
      bad_line(line, n, "standard id 0x" + std::string(id_text) + " is above 0x7FF");
    r.can_id = id;
  } else if (id_text.size() == 8) {
    if ((id & kCanErrFlag) != 0) {
      if ((id & ~(kErrMask | kCanErrFlag)) != 0)
        bad_line(line, n, "error frame id with EFF/RTR bits");
      r.can_id = id;
    } else {
      if (id > kCanEffMask)
        bad_line(line, n, "extended id 0x" + std::string(id_text) + " is above 0x1FFFFFFF");
      r.can_id = id | kCanEffFlag;
    }
  } else {
    bad_line(
        line, n,
        "the id '" + std::string(id_text) + "' must have 3 (standard) or 8 (extended) hex digits");
  }
  std::string_view data = frame.substr(hash + 1);
  if (!data.empty() && data[0] == '#') {
    bad_line(line, n,
             "a CAN FD frame (ID##FLAGS DATA): the CANopen transport carries classic frames only");
  }
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    if ((r.can_id & kCanErrFlag) != 0) bad_line(line, n, "an error frame cannot be a remote frame");
    r.can_id |= kCanRtrFlag;
    if (data.size() == 2 && data[1] >= '0' && data[1] <= '8') {
      r.len = static_cast<std::uint8_t>(data[1] - '0');
    } else if (data.size() != 1) {
      bad_line(line, n, "a remote frame is ID#R or ID#R0..ID#R8");
    }
  } else {
    std::size_t k = 0;
    while (k < data.size()) {
      if (data[k] == '.') {
        ++k;
        continue;
      }
      if (k + 1 >= data.size()) bad_line(line, n, "the data has an odd number of hex digits");
      const int hi = hex_value(data[k]);
      const int lo = hex_value(data[k + 1]);
      if (hi < 0 || lo < 0)
        bad_line(line, n, "the data '" + std::string(data) + "' is not hexadecimal");
      if (r.len == kCanMaxDlen)
        bad_line(line, n, "more than 8 data bytes (a classic CAN frame has 0..8)");
      r.data[r.len++] = static_cast<std::uint8_t>((hi << 4) | lo);
      k += 2;
    }
  }
  out.realtime_ns = sec * kNsPerSecond + usec * kNsPerUs;
  r.realtime_ns = out.realtime_ns;
  return out;
}

std::string read_can_log_key(config::MapReader& p) {
  if (!p.has("can_log")) return {};
  std::string path = p.string("can_log");
  if (path.empty()) {
    p.fail("can_log", "'' must be the path of the candump -l file (leave the key out for no log)");
  }
  return path;
}

std::vector<CandumpLine> read_candump_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the candump log");
  std::vector<CandumpLine> lines;
  std::string text;
  std::size_t n = 0;
  while (std::getline(in, text)) {
    ++n;
    bool blank = true;
    for (char c : text) blank = blank && (is_blank(c) || c == '\r');
    if (blank) continue;
    try {
      lines.push_back(parse_candump_line(text, n));
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(path + ": " + e.what());
    }
  }
  return lines;
}

LoggedCanBus::LoggedCanBus(std::unique_ptr<CanBus> inner, std::string iface,
                           const std::string& path, bool append)
    : inner_(std::move(inner)), iface_(std::move(iface)), path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC | (append ? O_APPEND : O_TRUNC), 0644);
  if (fd_ < 0) {
    throw std::runtime_error("can_log '" + path + "': cannot open: " + std::strerror(errno));
  }
  writer_ = std::thread([this] { writer_loop(); });
}

LoggedCanBus::~LoggedCanBus() {
  stop_.store(true, std::memory_order_release);
  if (writer_.joinable()) writer_.join();
  if (fd_ >= 0) ::close(fd_);
}

void LoggedCanBus::push(const CanFrame& f, std::int64_t realtime_ns) {
  CanLogRecord r;
  r.realtime_ns = realtime_ns;
  r.can_id = f.can_id;
  r.len = f.len > kCanMaxDlen ? static_cast<std::uint8_t>(kCanMaxDlen) : f.len;
  r.data = f.data;
  if (queue_.try_push(r)) {
    queued_.fetch_add(1, std::memory_order_relaxed);
  } else {
    dropped_.fetch_add(1, std::memory_order_relaxed);
  }
}

TxStatus LoggedCanBus::send(const CanFrame& frame) {
  // Stamped before the write: the peer may answer (and the answer be stamped
  // by the kernel) before write() returns to us, and the log must keep cause
  // before effect for canplayer.
  const std::int64_t t = realtime_now_ns();
  const TxStatus st = inner_->send(frame);
  if (st == TxStatus::kOk) push(frame, t);
  return st;
}

RxStatus LoggedCanBus::receive(TimeNs now, CanFrame& out) {
  const RxStatus st = inner_->receive(now, out);
  // The frame's age on the caller's clock, put on CLOCK_REALTIME.
  if (st == RxStatus::kFrame) push(out, realtime_now_ns() - (now - out.stamp_ns));
  return st;
}

std::unique_ptr<CanBus> with_can_log(std::unique_ptr<CanBus> bus, const std::string& iface,
                                     const std::string& path, bool& opened_before) {
  if (path.empty()) return bus;
  auto logged = std::make_unique<LoggedCanBus>(std::move(bus), iface, path, opened_before);
  opened_before = true;
  return logged;
}

CanLogCounters LoggedCanBus::log_counters() const {
  CanLogCounters c;
  c.queued = queued_.load(std::memory_order_relaxed);
  c.dropped = dropped_.load(std::memory_order_relaxed);
  c.written = written_.load(std::memory_order_relaxed);
  c.write_error = write_error_.load(std::memory_order_relaxed);
  return c;
}

void LoggedCanBus::writer_loop() {
  std::string batch;
  CanLogRecord r;
  for (;;) {
    // Read stop before draining: everything queued before the stop is written.
    const bool stopping = stop_.load(std::memory_order_acquire);
    batch.clear();
    std::uint64_t lines = 0;
    while (queue_.try_pop(r)) {
      batch += format_candump_line(r, iface_);
      batch.push_back('\n');
      ++lines;
    }
    if (!batch.empty() && !write_error_.load(std::memory_order_relaxed)) {
      const char* p = batch.data();
      std::size_t left = batch.size();
      while (left > 0) {
        const ssize_t w = ::write(fd_, p, left);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
          write_error_.store(true, std::memory_order_relaxed);
          break;
        }
        p += w;
        left -= static_cast<std::size_t>(w);
      }
      if (left == 0) written_.fetch_add(lines, std::memory_order_relaxed);
    }
    if (stopping) return;
    if (batch.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

}  // namespace craned::drivers::canopen
