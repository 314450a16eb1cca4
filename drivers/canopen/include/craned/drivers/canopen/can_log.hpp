// The raw-frame log of a CAN bus in can-utils' `candump -l` format, so that
// `canplayer -I FILE` replays it and every CAN tool reads it:
//
//   (1700000000.123456) vcan0 181#0102030405060708     data frame, standard id (3 hex digits)
//   (1700000000.123456) vcan0 1234ABCD#00              extended id (8 hex digits)
//   (1700000000.123456) vcan0 602#                     DLC 0
//   (1700000000.123456) vcan0 702#R                    remote frame (RTR), len 0
//   (1700000000.123456) vcan0 702#R1                   remote frame, len 1..8
//   (1700000000.123456) vcan0 20000004#0004000000000000   error frame (CAN_ERR_FLAG in the id)
//
// The time is CLOCK_REALTIME in seconds with 10 digits and microseconds with
// 6, as candump writes it (for a received frame the kernel's receive time,
// for a sent one the time just before its write, so that an answer to it is
// never stamped earlier). Hex digits are upper case. The
// CANopen transport carries classic frames only (len <= 8): it writes no CAN
// FD lines (`123##<flags><data>`), and the parser refuses them by name.
//
// LoggedCanBus wraps any CanBus and logs every frame it receives and sends:
// the RT side (send/receive) copies a fixed-size CanLogRecord into an
// SpscQueue and never blocks; a writer thread formats and writes the lines.
// A full queue drops the record and counts it (CanLogCounters::dropped).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/canopen/can_bus.hpp"
#include "craned/rt/spsc_queue.hpp"

namespace craned::drivers::canopen {

/// One logged frame: plain data, copied through the queue by value.
struct CanLogRecord {
  std::int64_t realtime_ns = 0;  ///< CLOCK_REALTIME of the receive or send
  std::uint32_t can_id = 0;      ///< id plus the EFF/RTR/ERR flags
  std::uint8_t len = 0;          ///< 0..8
  std::array<std::uint8_t, kCanMaxDlen> data{};
};

/// `(SSSSSSSSSS.UUUUUU) IFACE ID#DATA` without the newline. Pure, not RT (it
/// returns a string). A len above 8 is written as 8 (CanFrame never has more).
std::string format_candump_line(const CanLogRecord& record, std::string_view iface);

/// One parsed line of a candump -l log.
struct CandumpLine {
  std::int64_t realtime_ns = 0;
  std::string iface;
  CanLogRecord record;  ///< record.realtime_ns == realtime_ns
};

/// Parses one line (without its newline; a trailing '\r' or blanks are
/// ignored). Throws std::runtime_error "candump line N: 'TEXT': WHY" naming
/// `line_number` and the text, for anything that is not a classic frame in
/// the format above (CAN FD lines included).
CandumpLine parse_candump_line(std::string_view line, std::size_t line_number);

/// Every line of `path` (empty lines are skipped). Throws std::runtime_error
/// naming the file and, for a bad line, its number and text.
std::vector<CandumpLine> read_candump_log(const std::string& path);

/// The optional `can_log` key of a CANopen driver's parameters: the path of
/// the candump -l file, or "" when the key is absent. An empty value is an
/// error naming the key.
std::string read_can_log_key(config::MapReader& params);

struct CanLogCounters {
  std::uint64_t queued = 0;   ///< records handed to the writer
  std::uint64_t dropped = 0;  ///< records lost to a full queue (the writer fell behind)
  std::uint64_t written = 0;  ///< lines written by the writer thread
  bool write_error = false;   ///< a write failed; the writer stops writing
};

/// A CanBus that logs every frame its inner bus receives or sends.
class LoggedCanBus final : public CanBus {
 public:
  static constexpr std::size_t kQueueCapacity = 4096;  ///< ~40 s of a 100 frames/s bus

  /// Opens (creates or truncates; `append`: appends to) `path` and starts the
  /// writer thread. Not RT. Throws std::runtime_error naming the file when it
  /// cannot be opened.
  LoggedCanBus(std::unique_ptr<CanBus> inner, std::string iface, const std::string& path,
               bool append = false);
  /// Stops the writer after it has written every queued record, and closes
  /// the file. Not RT.
  ~LoggedCanBus() override;
  LoggedCanBus(const LoggedCanBus&) = delete;
  LoggedCanBus& operator=(const LoggedCanBus&) = delete;

  /// RT. Sends; a frame the inner bus took (kOk) is logged.
  TxStatus send(const CanFrame& frame) override;
  /// RT. Receives; a frame (kFrame) is logged with its receive time.
  RxStatus receive(TimeNs now, CanFrame& out) override;
  bool wait_readable(TimeNs timeout_ns) override { return inner_->wait_readable(timeout_ns); }
  const BusCounters& counters() const override { return inner_->counters(); }

  /// Any thread. A snapshot of the log's counters.
  CanLogCounters log_counters() const;
  const std::string& path() const { return path_; }

 private:
  void push(const CanFrame& frame, std::int64_t realtime_ns);
  void writer_loop();

  std::unique_ptr<CanBus> inner_;
  std::string iface_;
  std::string path_;
  int fd_ = -1;
  rt::SpscQueue<CanLogRecord, kQueueCapacity> queue_;
  std::atomic<std::uint64_t> queued_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<bool> write_error_{false};
  std::atomic<bool> stop_{false};
  std::thread writer_;
};

/// Not RT (activate). `bus` as it is when `path` is empty; else wrapped in a
/// LoggedCanBus on `path`: truncated when `opened_before` is false (the
/// driver's first activate), appended to after that; sets `opened_before`.
/// Throws std::runtime_error naming the file when it cannot be opened.
std::unique_ptr<CanBus> with_can_log(std::unique_ptr<CanBus> bus, const std::string& iface,
                                     const std::string& path, bool& opened_before);

}  // namespace craned::drivers::canopen
