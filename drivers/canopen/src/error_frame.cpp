#include "craned/drivers/canopen/error_frame.hpp"

namespace craned::drivers::canopen {

std::optional<ErrorFrameInfo> decode_error_frame(const CanFrame& f) {
  if (!f.is_error() || f.len != kErrorFrameLen) return std::nullopt;
  ErrorFrameInfo e;
  e.classes = f.can_id & kCanEffMask;
  e.bus_off = (e.classes & kErrBusOff) != 0;
  e.restarted = (e.classes & kErrRestarted) != 0;
  e.tx_timeout = (e.classes & kErrTxTimeout) != 0;
  e.no_ack = (e.classes & kErrAck) != 0;
  e.protocol = (e.classes & kErrProt) != 0;
  e.transceiver = (e.classes & kErrTrx) != 0;
  if (e.classes & kErrCrtl) {
    const std::uint8_t c = f.data[1];
    e.controller_overflow = (c & (kCrtlRxOverflow | kCrtlTxOverflow)) != 0;
    e.error_warning = (c & (kCrtlRxWarning | kCrtlTxWarning)) != 0;
    e.error_passive = (c & (kCrtlRxPassive | kCrtlTxPassive)) != 0;
    e.back_to_active = (c & kCrtlActive) != 0;
  }
  if (e.classes & kErrCnt) {
    e.has_counters = true;
    e.tx_error_count = f.data[6];
    e.rx_error_count = f.data[7];
  }
  return e;
}

CanFrame make_error_frame(std::uint32_t classes, std::uint8_t controller_status,
                          std::uint8_t tx_errors, std::uint8_t rx_errors) {
  CanFrame f;
  f.can_id = kCanErrFlag | (classes & kCanEffMask);
  f.len = kErrorFrameLen;
  f.data[1] = controller_status;
  f.data[6] = tx_errors;
  f.data[7] = rx_errors;
  return f;
}

bool BusHealth::on_error_frame(const CanFrame& f) {
  const auto e = decode_error_frame(f);
  if (!e) {
    ++malformed_;
    return false;
  }
  ++error_frames_;
  if (e->bus_off) {
    if (!bus_off_) ++bus_off_count_;
    bus_off_ = true;
  }
  if (e->restarted) {
    ++restart_count_;
    bus_off_ = false;
    error_passive_ = false;
  }
  if (e->error_passive) error_passive_ = true;
  if (e->back_to_active) error_passive_ = false;
  if (e->controller_overflow) ++overflow_count_;
  if (e->has_counters) {
    tx_errors_ = e->tx_error_count;
    rx_errors_ = e->rx_error_count;
  }
  return true;
}

}  // namespace craned::drivers::canopen
