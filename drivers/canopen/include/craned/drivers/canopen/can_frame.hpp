// A classic CAN frame as the CANopen code sees it, with the flag layout of
// linux/can.h so that SocketCAN frames copy over unchanged, plus little-endian
// helpers for CANopen payloads. Plain data: used in the real-time cycle.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>

#include "craned/drivers/types.hpp"

namespace craned::drivers::canopen {

// can_id flags and masks, as in linux/can.h.
inline constexpr std::uint32_t kCanEffFlag = 0x80000000U;  ///< 29-bit extended id
inline constexpr std::uint32_t kCanRtrFlag = 0x40000000U;  ///< remote transmission request
inline constexpr std::uint32_t kCanErrFlag = 0x20000000U;  ///< error frame (linux/can/error.h)
inline constexpr std::uint32_t kCanSffMask = 0x000007FFU;
inline constexpr std::uint32_t kCanEffMask = 0x1FFFFFFFU;
inline constexpr std::size_t kCanMaxDlen = 8;

struct CanFrame {
  std::uint32_t can_id = 0;  ///< identifier plus the flags above
  std::uint8_t len = 0;      ///< payload bytes used, 0..8
  std::array<std::uint8_t, kCanMaxDlen> data{};
  TimeNs stamp_ns = 0;  ///< when it was received, on the caller's clock

  bool is_extended() const { return (can_id & kCanEffFlag) != 0; }
  bool is_rtr() const { return (can_id & kCanRtrFlag) != 0; }
  bool is_error() const { return (can_id & kCanErrFlag) != 0; }
  /// A standard (11-bit) data frame: the only kind CANopen uses.
  bool is_standard_data() const {
    return (can_id & (kCanEffFlag | kCanRtrFlag | kCanErrFlag)) == 0;
  }
  /// The 11-bit COB-ID; only meaningful when is_standard_data().
  std::uint16_t cob_id() const { return static_cast<std::uint16_t>(can_id & kCanSffMask); }
};

/// A standard data frame with COB-ID `cob_id` and up to 8 payload bytes.
inline CanFrame make_frame(std::uint16_t cob_id, std::initializer_list<std::uint8_t> bytes) {
  CanFrame f;
  f.can_id = cob_id & kCanSffMask;
  for (std::uint8_t b : bytes) {
    if (f.len == kCanMaxDlen) break;
    f.data[f.len++] = b;
  }
  return f;
}

inline std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline std::int16_t get_i16(const std::uint8_t* p) {
  return static_cast<std::int16_t>(get_u16(p));
}
inline std::int32_t get_i32(const std::uint8_t* p) {
  return static_cast<std::int32_t>(get_u32(p));
}
inline void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace craned::drivers::canopen
