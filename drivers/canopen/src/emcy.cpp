#include "craned/drivers/canopen/emcy.hpp"

#include "craned/drivers/canopen/nmt.hpp"

namespace craned::drivers::canopen {

std::optional<Emcy> decode_emcy(const CanFrame& f, std::uint8_t node) {
  if (!f.is_standard_data() || f.cob_id() != kCobEmcy + node || f.len != 8) return std::nullopt;
  Emcy e;
  e.code = get_u16(&f.data[0]);
  e.error_register = f.data[2];
  for (int i = 0; i < 5; ++i)
    e.vendor[static_cast<std::size_t>(i)] = f.data[static_cast<std::size_t>(3 + i)];
  return e;
}

CanFrame make_emcy(std::uint8_t node, const Emcy& e) {
  CanFrame f;
  f.can_id = kCobEmcy + node;
  f.len = 8;
  put_u16(&f.data[0], e.code);
  f.data[2] = e.error_register;
  for (int i = 0; i < 5; ++i)
    f.data[static_cast<std::size_t>(3 + i)] = e.vendor[static_cast<std::size_t>(i)];
  return f;
}

const char* emcy_text(std::uint16_t code) {
  if (code == 0x0000) return "error reset / no error";
  switch (code) {
    case kEmcyCanOverrun:
      return "CAN overrun (objects lost)";
    case kEmcyCanPassive:
      return "CAN in error passive mode";
    case kEmcyHeartbeat:
      return "life guard / heartbeat error";
    case kEmcyBusOffRecovered:
      return "recovered from bus off";
    case 0x8250:
      return "RPDO timeout";
    default:
      break;
  }
  if ((code >> 8) == 0xFF) return "device specific";
  switch (code >> 12) {
    case 0x1:
      return "generic error";
    case 0x2:
      return "current";
    case 0x3:
      return "voltage";
    case 0x4:
      return "temperature";
    case 0x5:
      return "device hardware";
    case 0x6:
      return "device software";
    case 0x7:
      return "additional modules";
    case 0x8:
      return "monitoring / communication";
    case 0x9:
      return "external error";
    case 0xF:
      return "additional functions";
    default:
      return "unknown";
  }
}

}  // namespace craned::drivers::canopen
