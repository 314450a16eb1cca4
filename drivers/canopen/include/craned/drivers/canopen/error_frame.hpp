// SocketCAN error frames (linux/can/error.h) decoded into plain flags, and
// BusHealth, which turns a stream of them into the bus state a driver acts
// on (bus-off latched until the controller restarts). RT, allocation-free.
#pragma once

#include <cstdint>
#include <optional>

#include "craned/drivers/canopen/can_frame.hpp"

namespace craned::drivers::canopen {

// Error classes (can_id bits of an error frame).
inline constexpr std::uint32_t kErrTxTimeout = 0x001;
inline constexpr std::uint32_t kErrLostArb = 0x002;
inline constexpr std::uint32_t kErrCrtl = 0x004;
inline constexpr std::uint32_t kErrProt = 0x008;
inline constexpr std::uint32_t kErrTrx = 0x010;
inline constexpr std::uint32_t kErrAck = 0x020;
inline constexpr std::uint32_t kErrBusOff = 0x040;
inline constexpr std::uint32_t kErrBusError = 0x080;
inline constexpr std::uint32_t kErrRestarted = 0x100;
inline constexpr std::uint32_t kErrCnt = 0x200;
/// The error classes we subscribe to (bus errors are left out: they flood).
inline constexpr std::uint32_t kUsefulErrorMask =
    kErrTxTimeout | kErrCrtl | kErrProt | kErrTrx | kErrAck | kErrBusOff | kErrRestarted | kErrCnt;
// Controller status, data[1] of a kErrCrtl frame.
inline constexpr std::uint8_t kCrtlRxOverflow = 0x01;
inline constexpr std::uint8_t kCrtlTxOverflow = 0x02;
inline constexpr std::uint8_t kCrtlRxWarning = 0x04;
inline constexpr std::uint8_t kCrtlTxWarning = 0x08;
inline constexpr std::uint8_t kCrtlRxPassive = 0x10;
inline constexpr std::uint8_t kCrtlTxPassive = 0x20;
inline constexpr std::uint8_t kCrtlActive = 0x40;
/// An error frame always carries 8 data bytes (CAN_ERR_DLC).
inline constexpr std::uint8_t kErrorFrameLen = 8;

struct ErrorFrameInfo {
  std::uint32_t classes = 0;  ///< the error-class bits of can_id
  bool bus_off = false;
  bool restarted = false;
  bool error_passive = false;  ///< rx or tx passive
  bool error_warning = false;  ///< rx or tx warning
  bool back_to_active = false;
  bool controller_overflow = false;  ///< rx or tx buffer overflow in the controller
  bool tx_timeout = false;
  bool no_ack = false;
  bool protocol = false;
  bool transceiver = false;
  bool has_counters = false;
  std::uint8_t tx_error_count = 0;
  std::uint8_t rx_error_count = 0;
};

/// Decodes an error frame; nullopt when `f` is not one or its length is not 8.
std::optional<ErrorFrameInfo> decode_error_frame(const CanFrame& f);

/// Builds an error frame (for tests and the simulator's bus-off injection).
CanFrame make_error_frame(std::uint32_t classes, std::uint8_t controller_status = 0,
                          std::uint8_t tx_errors = 0, std::uint8_t rx_errors = 0);

/// The bus state seen through error frames.
class BusHealth {
 public:
  /// Feeds one frame; returns false when it is not a valid error frame.
  bool on_error_frame(const CanFrame& f);
  /// Bus-off seen and no restart since.
  bool bus_off() const { return bus_off_; }
  bool error_passive() const { return error_passive_; }
  std::uint64_t bus_off_count() const { return bus_off_count_; }
  std::uint64_t restart_count() const { return restart_count_; }
  std::uint64_t overflow_count() const { return overflow_count_; }
  std::uint64_t error_frames() const { return error_frames_; }
  std::uint64_t malformed_error_frames() const { return malformed_; }
  std::uint8_t tx_error_count() const { return tx_errors_; }
  std::uint8_t rx_error_count() const { return rx_errors_; }

 private:
  bool bus_off_ = false;
  bool error_passive_ = false;
  std::uint64_t bus_off_count_ = 0;
  std::uint64_t restart_count_ = 0;
  std::uint64_t overflow_count_ = 0;
  std::uint64_t error_frames_ = 0;
  std::uint64_t malformed_ = 0;
  std::uint8_t tx_errors_ = 0;
  std::uint8_t rx_errors_ = 0;
};

}  // namespace craned::drivers::canopen
