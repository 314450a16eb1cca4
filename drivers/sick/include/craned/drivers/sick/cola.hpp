// SICK CoLa A (ASCII) codec: the pieces between TCP bytes and a RangeScan.
//
//   bytes --Framer--> telegram payloads (between STX 0x02 and ETX 0x03)
//         --Tokens--> space-separated tokens
//         --parse_scandata()--> ScanTelegram + RangeScan (SI units)
//
// Everything here is pure: no sockets, no clocks, no threads, no allocation
// after construction. It runs on the driver's I/O thread (not the RT cycle)
// and in the unit tests and the fuzz target. Facts from
// shared/reference/protocols.md ("SICK CoLa A").
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "craned/drivers/types.hpp"

namespace craned::drivers::sick {

inline constexpr char kStx = 0x02;
inline constexpr char kEtx = 0x03;

/// A full LMS1xx scan with an RSSI channel is ~16 kB; anything beyond this
/// bound is not a telegram we understand.
inline constexpr std::size_t kDefaultMaxTelegramBytes = 64 * 1024;

// ---------------------------------------------------------------------------
// Framer: reassembles STX ... ETX telegrams across arbitrary TCP reads.

struct FramerStats {
  std::uint64_t frames = 0;            ///< complete telegrams delivered
  std::uint64_t junk_bytes = 0;        ///< bytes outside any frame (dropped)
  std::uint64_t oversized_frames = 0;  ///< no ETX within max_bytes: dropped
  std::uint64_t truncated_frames =
      0;  ///< an STX arrived inside a frame: the partial one is dropped
};

class Framer {
 public:
  /// `max_bytes`: longest payload (without STX/ETX) accepted. Allocates once, here.
  explicit Framer(std::size_t max_bytes = kDefaultMaxTelegramBytes);

  /// Feeds the next bytes of the stream. Calls `on_frame(std::string_view payload)`
  /// for every complete telegram, in order; the view is valid only during the
  /// call. A partial telegram at the end is kept for the next feed().
  template <typename OnFrame>
  void feed(std::span<const char> bytes, OnFrame&& on_frame) {
    for (const char c : bytes) {
      if (push(c)) on_frame(std::string_view(buffer_.data(), length_));
    }
  }

  /// Drops any partial telegram (e.g. after a reconnect). Keeps the counters.
  void reset();
  const FramerStats& stats() const { return stats_; }
  bool in_frame() const { return state_ == State::kInFrame; }

 private:
  enum class State : std::uint8_t { kIdle, kInFrame, kSkipping };
  /// True when `c` completed a telegram (buffer_[0, length_) holds it).
  bool push(char c);

  std::vector<char> buffer_;
  std::size_t length_ = 0;
  State state_ = State::kIdle;
  FramerStats stats_;
};

// ---------------------------------------------------------------------------
// Tokens and numbers.

/// Walks the space-separated tokens of one payload without copying.
class Tokens {
 public:
  explicit Tokens(std::string_view payload) : rest_(payload) {}
  /// The next token, or nullopt at the end. Runs of spaces count as one.
  std::optional<std::string_view> next();
  bool at_end();

 private:
  std::string_view rest_;
};

/// A CoLa A number: bare = hex ("1F4"), leading '+'/'-' = decimal ("+500").
/// Unsigned fields: hex up to 32 bits or non-negative decimal.
std::optional<std::uint32_t> parse_uint(std::string_view token);
/// Signed 32-bit fields: hex is the two's complement ("FFF92230" = -450000).
std::optional<std::int32_t> parse_int(std::string_view token);
/// IEEE-754 single precision as 8 hex digits ("3F800000" = 1.0).
std::optional<float> parse_float_hex(std::string_view token);

// ---------------------------------------------------------------------------
// LMDscandata.

enum class ScanError : std::uint8_t {
  kNone = 0,
  kNotScanData,    ///< not "sSN LMDscandata" / "sRA LMDscandata"
  kMissingField,   ///< the telegram ends inside the header
  kBadNumber,      ///< a field is not a valid number
  kBadChannel,     ///< no DIST1 channel, unknown channel name, too many channels
  kBadValue,       ///< a number out of its range (scale <= 0, step 0, ...)
  kTooManyBeams,   ///< count > RangeScan::kMaxBeams
  kCountMismatch,  ///< the channel's count does not match the tokens that follow
};
inline constexpr int kScanErrorCount = 8;
const char* to_string(ScanError e);

struct ScanParseError {
  ScanError code = ScanError::kNone;
  const char* field = "";  ///< the field the parser was reading (a literal)
  explicit operator bool() const { return code != ScanError::kNone; }
};

/// The header fields of one LMDscandata telegram that the driver uses.
struct ScanTelegram {
  std::uint32_t version = 0;
  std::uint32_t device_number = 0;
  std::uint32_t serial_number = 0;
  std::uint32_t device_status[2] = {0, 0};  ///< "0 0" = OK
  std::uint32_t telegram_counter = 0;
  std::uint32_t scan_counter = 0;
  std::uint32_t time_since_startup_us = 0;
  std::uint32_t time_of_transmission_us = 0;
  double scan_frequency_hz = 0.0;
  double measurement_frequency_hz = 0.0;
  std::uint32_t encoders = 0;
  std::int32_t start_angle_e4deg = 0;  ///< as sent: 1/10000 deg in the device's angle convention
  std::uint32_t angle_step_e4deg = 0;
  int count = 0;          ///< DIST1 beams
  bool has_rssi = false;  ///< an RSSI1 channel was present (and skipped)

  bool status_ok() const { return device_status[0] == 0 && device_status[1] == 0; }
};

struct ScanParseOptions {
  /// The telegram angle (deg) of the scanner's own x axis. LMS1xx and TiM5xx
  /// count angles from their right-hand side, so straight ahead is 90 deg:
  /// RangeScan angle = telegram angle - x_axis_angle_deg (the same as
  /// sick_scan_xd and the LMS1xx driver). Mounting is not done here.
  double x_axis_angle_deg = 90.0;
};

/// Parses the payload of an `sSN LMDscandata` or `sRA LMDscandata` telegram.
/// On success fills `meta` and `scan` (count, angles, ranges in m; a raw range
/// of 0 is no echo and stays 0.0f); scan.header.valid = meta.status_ok();
/// stamp, sequence, range_min_m and range_max_m are left to the caller.
/// On failure returns the reason; `scan` and `meta` are then unspecified.
ScanParseError parse_scandata(std::string_view payload, const ScanParseOptions& options,
                              ScanTelegram& meta, RangeScan& scan);

// ---------------------------------------------------------------------------
// Replies to the start-up requests.

/// True when `payload` is "sSN LMDscandata ..." or "sRA LMDscandata ...".
bool is_scandata(std::string_view payload);

/// A reply: its type ("sAN", "sRA", "sEA", "sWA", "sFA", ...), its command
/// name and the first value after the name (if any and numeric).
struct Reply {
  std::string_view type;
  std::string_view name;               ///< empty for "sFA <code>"
  std::optional<std::uint32_t> value;  ///< for sFA: the error code
};
std::optional<Reply> parse_reply(std::string_view payload);

}  // namespace craned::drivers::sick
