// CiA 301 SDO client, expedited transfers only (every object this project
// touches is at most 4 bytes). SdoClient is a non-blocking state machine
// stepped with time passed in (RT-safe); StartupLink is the blocking helper
// that activate() uses: it loops on poll with real time.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "craned/drivers/canopen/can_bus.hpp"

namespace craned::drivers::canopen {

// Abort codes (CiA 301 table 22, the ones we name).
inline constexpr std::uint32_t kSdoAbortToggle = 0x05030000;
inline constexpr std::uint32_t kSdoAbortTimeout = 0x05040000;
inline constexpr std::uint32_t kSdoAbortBadCommand = 0x05040001;
inline constexpr std::uint32_t kSdoAbortReadOnly = 0x06010002;
inline constexpr std::uint32_t kSdoAbortWriteOnly = 0x06010001;
inline constexpr std::uint32_t kSdoAbortNoObject = 0x06020000;
inline constexpr std::uint32_t kSdoAbortNotMappable = 0x06040041;
inline constexpr std::uint32_t kSdoAbortLength = 0x06070010;
inline constexpr std::uint32_t kSdoAbortNoSubindex = 0x06090011;
inline constexpr std::uint32_t kSdoAbortBadValue = 0x06090030;
inline constexpr std::uint32_t kSdoAbortGeneral = 0x08000000;
inline constexpr std::uint32_t kSdoAbortDeviceState = 0x08000022;

/// Text for an abort code ("object does not exist", ...; "unknown abort code").
const char* sdo_abort_text(std::uint32_t code);

enum class SdoError : std::uint8_t {
  kNone,
  kAborted,     ///< the server aborted; see abort_code()
  kTimeout,     ///< no reply in time (we sent an abort 0x05040000)
  kWrongEcho,   ///< the reply names another index/subindex
  kProtocol,    ///< unexpected command byte, segmented reply, bad length
  kSendFailed,  ///< the request could not be queued
  kBusy,        ///< a transfer was started while one was running
};
const char* to_string(SdoError e);

/// Builders shared with the simulated SDO server and the tests.
CanFrame make_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                           std::uint32_t value, std::uint8_t size);
CanFrame make_sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub);
CanFrame make_sdo_abort(std::uint16_t cob_id, std::uint16_t index, std::uint8_t sub,
                        std::uint32_t code);

class SdoClient {
 public:
  enum class State : std::uint8_t { kIdle, kBusy, kDone, kFailed };

  SdoClient() = default;
  SdoClient(std::uint8_t node, TimeNs timeout_ns) : node_(node), timeout_ns_(timeout_ns) {}

  /// Starts an expedited download of `size` (1..4) bytes of `value`.
  /// False (state kFailed) when the request could not be sent or a transfer runs.
  bool start_download(TimeNs now, CanBus& bus, std::uint16_t index, std::uint8_t sub,
                      std::uint32_t value, std::uint8_t size);
  bool start_upload(TimeNs now, CanBus& bus, std::uint16_t index, std::uint8_t sub);
  /// RT. Returns true when `f` is an SDO reply from our server (0x580+node),
  /// whether or not it was the one expected.
  bool on_frame(const CanFrame& f);
  /// RT. Detects the timeout (and sends the abort to the server).
  void step(TimeNs now, CanBus& bus);

  State state() const { return state_; }
  SdoError error() const { return error_; }
  std::uint32_t abort_code() const { return abort_code_; }
  /// Uploaded value (little-endian, zero-extended) and its size in bytes.
  std::uint32_t value() const { return value_; }
  std::uint8_t size() const { return size_; }
  std::uint16_t index() const { return index_; }
  std::uint8_t subindex() const { return sub_; }
  std::uint64_t stray_replies() const { return stray_; }
  /// "0x6060:00: aborted 0x06090030 (value range exceeded)" etc.
  std::string describe() const;

 private:
  void fail(SdoError e, std::uint32_t abort = 0);
  std::uint8_t node_ = 0;
  TimeNs timeout_ns_ = 0;
  State state_ = State::kIdle;
  SdoError error_ = SdoError::kNone;
  bool upload_ = false;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  TimeNs deadline_ns_ = 0;
  std::uint32_t abort_code_ = 0;
  std::uint32_t value_ = 0;
  std::uint8_t size_ = 0;
  std::uint64_t stray_ = 0;
};

/// Monotonic nanoseconds (CLOCK_MONOTONIC).
TimeNs monotonic_now_ns();
using Clock = std::function<TimeNs()>;

/// Not RT. Start-up helper: runs `on_frame` for everything received and
/// `service` (heartbeat producer, ...) while waiting for a condition, in real
/// time measured by `clock` but expressed on the caller's time base (`now`
/// given to activate() plus the time elapsed since).
class StartupLink {
 public:
  using FrameFn = std::function<void(const CanFrame&, TimeNs now)>;
  using ServiceFn = std::function<void(TimeNs now)>;
  StartupLink(CanBus& bus, Clock clock, TimeNs caller_now, FrameFn on_frame, ServiceFn service);

  TimeNs now() const;
  /// Drains the bus and services once, then waits on the bus until `done(now)`
  /// or `timeout_ns` passed. Returns whether done() became true. A bus read
  /// error ends the wait (false).
  bool run_until(TimeNs timeout_ns, const std::function<bool(TimeNs)>& done);
  /// Blocking transfers with `sdo` (its own timeout applies). Return "" on
  /// success, else what went wrong (SdoClient::describe()).
  std::string download(SdoClient& sdo, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                       std::uint8_t size);
  std::string upload(SdoClient& sdo, std::uint16_t index, std::uint8_t sub, std::uint32_t& value);
  bool bus_failed() const { return bus_failed_; }

 private:
  void pump(TimeNs now);
  CanBus& bus_;
  Clock clock_;
  TimeNs caller_now_;
  TimeNs clock_start_;
  FrameFn on_frame_;
  ServiceFn service_;
  bool bus_failed_ = false;
};

}  // namespace craned::drivers::canopen
