// CiA 301 emergency messages (EMCY, COB-ID 0x80 + node): decode and encode.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "craned/drivers/canopen/can_frame.hpp"

namespace craned::drivers::canopen {

struct Emcy {
  std::uint16_t code = 0;           ///< 0x0000 = error reset / no error
  std::uint8_t error_register = 0;  ///< object 0x1001
  std::array<std::uint8_t, 5> vendor{};
  bool is_reset() const { return code == 0; }
};

// A few codes used here.
inline constexpr std::uint16_t kEmcyGeneric = 0x1000;
inline constexpr std::uint16_t kEmcyOvercurrent = 0x2310;
inline constexpr std::uint16_t kEmcyCanOverrun = 0x8110;
inline constexpr std::uint16_t kEmcyCanPassive = 0x8120;
inline constexpr std::uint16_t kEmcyHeartbeat = 0x8130;
inline constexpr std::uint16_t kEmcyBusOffRecovered = 0x8140;
inline constexpr std::uint16_t kEmcyRpdoTimeout = 0x8250;
/// Error register 0x1001 bits.
inline constexpr std::uint8_t kErrorRegisterGeneric = 0x01;
inline constexpr std::uint8_t kErrorRegisterCommunication = 0x10;

/// nullopt unless `f` is a standard data frame 0x80+node with 8 bytes.
std::optional<Emcy> decode_emcy(const CanFrame& f, std::uint8_t node);
CanFrame make_emcy(std::uint8_t node, const Emcy& e);
/// "overcurrent", "heartbeat/guarding", ... from the code's class.
const char* emcy_text(std::uint16_t code);

}  // namespace craned::drivers::canopen
