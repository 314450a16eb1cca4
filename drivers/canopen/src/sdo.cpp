#include "craned/drivers/canopen/sdo.hpp"

#include <time.h>

#include <algorithm>
#include <cstdio>

#include "craned/drivers/canopen/nmt.hpp"

namespace craned::drivers::canopen {
namespace {

// Command specifiers (byte 0 of an SDO frame).
constexpr std::uint8_t kCcsDownloadExpedited = 0x23;  // | (4 - n) << 2, size indicated
constexpr std::uint8_t kScsDownloadConfirm = 0x60;
constexpr std::uint8_t kCcsUploadRequest = 0x40;
constexpr std::uint8_t kScsUploadMask = 0xE0;
constexpr std::uint8_t kScsUpload = 0x40;
constexpr std::uint8_t kAbort = 0x80;

}  // namespace

const char* sdo_abort_text(std::uint32_t code) {
  switch (code) {
    case kSdoAbortToggle:
      return "toggle bit not alternated";
    case kSdoAbortTimeout:
      return "SDO protocol timed out";
    case kSdoAbortBadCommand:
      return "command specifier not valid or unknown";
    case 0x05040005:
      return "out of memory";
    case kSdoAbortWriteOnly:
      return "attempt to read a write only object";
    case kSdoAbortReadOnly:
      return "attempt to write a read only object";
    case 0x06010000:
      return "unsupported access to an object";
    case kSdoAbortNoObject:
      return "object does not exist in the object dictionary";
    case kSdoAbortNotMappable:
      return "object cannot be mapped to the PDO";
    case 0x06040042:
      return "PDO length exceeded";
    case 0x06040043:
      return "general parameter incompatibility";
    case 0x06040047:
      return "general internal incompatibility in the device";
    case 0x06060000:
      return "access failed due to a hardware error";
    case kSdoAbortLength:
      return "data type does not match, length of service parameter does not match";
    case 0x06070012:
      return "data type does not match, length too high";
    case 0x06070013:
      return "data type does not match, length too low";
    case kSdoAbortNoSubindex:
      return "sub-index does not exist";
    case kSdoAbortBadValue:
      return "invalid value for parameter (download only)";
    case 0x06090031:
      return "value of parameter written too high";
    case 0x06090032:
      return "value of parameter written too low";
    case 0x06090036:
      return "maximum value is less than minimum value";
    case kSdoAbortGeneral:
      return "general error";
    case 0x08000020:
      return "data cannot be transferred or stored to the application";
    case 0x08000021:
      return "data cannot be transferred because of local control";
    case kSdoAbortDeviceState:
      return "data cannot be transferred because of the present device state";
    default:
      return "unknown abort code";
  }
}

const char* to_string(SdoError e) {
  switch (e) {
    case SdoError::kNone:
      return "ok";
    case SdoError::kAborted:
      return "aborted";
    case SdoError::kTimeout:
      return "timeout";
    case SdoError::kWrongEcho:
      return "reply for another object";
    case SdoError::kProtocol:
      return "protocol error";
    case SdoError::kSendFailed:
      return "send failed";
    case SdoError::kBusy:
      return "client busy";
  }
  return "?";
}

CanFrame make_sdo_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub,
                           std::uint32_t value, std::uint8_t size) {
  size = std::clamp<std::uint8_t>(size, 1, 4);
  CanFrame f;
  f.can_id = kCobSdoRx + node;
  f.len = 8;
  f.data[0] = static_cast<std::uint8_t>(kCcsDownloadExpedited | ((4 - size) << 2));
  put_u16(&f.data[1], index);
  f.data[3] = sub;
  const std::uint32_t mask = size == 4 ? 0xFFFFFFFFU : ((1U << (8 * size)) - 1U);
  put_u32(&f.data[4], value & mask);
  return f;
}

CanFrame make_sdo_upload_request(std::uint8_t node, std::uint16_t index, std::uint8_t sub) {
  CanFrame f;
  f.can_id = kCobSdoRx + node;
  f.len = 8;
  f.data[0] = kCcsUploadRequest;
  put_u16(&f.data[1], index);
  f.data[3] = sub;
  return f;
}

CanFrame make_sdo_abort(std::uint16_t cob_id, std::uint16_t index, std::uint8_t sub,
                        std::uint32_t code) {
  CanFrame f;
  f.can_id = cob_id & kCanSffMask;
  f.len = 8;
  f.data[0] = kAbort;
  put_u16(&f.data[1], index);
  f.data[3] = sub;
  put_u32(&f.data[4], code);
  return f;
}

bool SdoClient::start_download(TimeNs now, CanBus& bus, std::uint16_t index, std::uint8_t sub,
                               std::uint32_t value, std::uint8_t size) {
  if (state_ == State::kBusy) {
    error_ = SdoError::kBusy;
    return false;
  }
  upload_ = false;
  index_ = index;
  sub_ = sub;
  abort_code_ = 0;
  value_ = value;
  size_ = size;
  error_ = SdoError::kNone;
  if (size < 1 || size > 4) {
    fail(SdoError::kProtocol);
    return false;
  }
  if (bus.send(make_sdo_download(node_, index, sub, value, size)) != TxStatus::kOk) {
    fail(SdoError::kSendFailed);
    return false;
  }
  state_ = State::kBusy;
  deadline_ns_ = now + timeout_ns_;
  return true;
}

bool SdoClient::start_upload(TimeNs now, CanBus& bus, std::uint16_t index, std::uint8_t sub) {
  if (state_ == State::kBusy) {
    error_ = SdoError::kBusy;
    return false;
  }
  upload_ = true;
  index_ = index;
  sub_ = sub;
  abort_code_ = 0;
  value_ = 0;
  size_ = 0;
  error_ = SdoError::kNone;
  if (bus.send(make_sdo_upload_request(node_, index, sub)) != TxStatus::kOk) {
    fail(SdoError::kSendFailed);
    return false;
  }
  state_ = State::kBusy;
  deadline_ns_ = now + timeout_ns_;
  return true;
}

void SdoClient::fail(SdoError e, std::uint32_t abort) {
  state_ = State::kFailed;
  error_ = e;
  abort_code_ = abort;
}

bool SdoClient::on_frame(const CanFrame& f) {
  if (!f.is_standard_data() || f.cob_id() != kCobSdoTx + node_) return false;
  if (state_ != State::kBusy) {
    ++stray_;  // a late reply after a timeout, or a server talking by itself
    return true;
  }
  if (f.len != 8) {
    fail(SdoError::kProtocol);
    return true;
  }
  const std::uint8_t cmd = f.data[0];
  const std::uint16_t index = get_u16(&f.data[1]);
  const std::uint8_t sub = f.data[3];
  if (cmd == kAbort) {
    // An abort is an answer even when it names another object; report both.
    if (index != index_ || sub != sub_) {
      fail(SdoError::kWrongEcho, get_u32(&f.data[4]));
    } else {
      fail(SdoError::kAborted, get_u32(&f.data[4]));
    }
    return true;
  }
  if (index != index_ || sub != sub_) {
    fail(SdoError::kWrongEcho);
    return true;
  }
  if (!upload_) {
    if (cmd != kScsDownloadConfirm) {
      fail(SdoError::kProtocol);
      return true;
    }
    state_ = State::kDone;
    return true;
  }
  // Upload reply: 010x nnes. Expedited (e=1) only.
  if ((cmd & kScsUploadMask) != kScsUpload || (cmd & 0x02) == 0) {
    fail(SdoError::kProtocol);
    return true;
  }
  const bool size_indicated = (cmd & 0x01) != 0;
  const std::uint8_t n = size_indicated ? static_cast<std::uint8_t>(4 - ((cmd >> 2) & 0x03)) : 4;
  std::uint32_t v = get_u32(&f.data[4]);
  if (n < 4) v &= (1U << (8 * n)) - 1U;
  value_ = v;
  size_ = n;
  state_ = State::kDone;
  return true;
}

void SdoClient::step(TimeNs now, CanBus& bus) {
  if (state_ != State::kBusy || now < deadline_ns_) return;
  // Tell the server we gave up, so that it drops the transfer too.
  (void)bus.send(make_sdo_abort(static_cast<std::uint16_t>(kCobSdoRx + node_), index_, sub_,
                                kSdoAbortTimeout));
  fail(SdoError::kTimeout);
}

std::string SdoClient::describe() const {
  char buf[160];
  const char* op = upload_ ? "upload" : "download";
  switch (error_) {
    case SdoError::kAborted:
      std::snprintf(buf, sizeof buf, "SDO %s 0x%04X:%02X of node %u: aborted 0x%08X (%s)", op,
                    index_, sub_, node_, abort_code_, sdo_abort_text(abort_code_));
      break;
    case SdoError::kWrongEcho:
      std::snprintf(buf, sizeof buf,
                    "SDO %s 0x%04X:%02X of node %u: the reply names another object", op, index_,
                    sub_, node_);
      break;
    default:
      std::snprintf(buf, sizeof buf, "SDO %s 0x%04X:%02X of node %u: %s", op, index_, sub_, node_,
                    to_string(error_));
  }
  return buf;
}

TimeNs monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

StartupLink::StartupLink(CanBus& bus, Clock clock, TimeNs caller_now, FrameFn on_frame,
                         ServiceFn service)
    : bus_(bus),
      clock_(std::move(clock)),
      caller_now_(caller_now),
      clock_start_(clock_()),
      on_frame_(std::move(on_frame)),
      service_(std::move(service)) {}

TimeNs StartupLink::now() const {
  return caller_now_ + (clock_() - clock_start_);
}

void StartupLink::pump(TimeNs now) {
  // Malformed reads are skipped (the bus counts them in rx_malformed).
  if (drain_bus(bus_, now, 1024, [&](const CanFrame& f) { on_frame_(f, now); }).read_error) {
    bus_failed_ = true;
  }
  if (service_) service_(now);
}

bool StartupLink::run_until(TimeNs timeout_ns, const std::function<bool(TimeNs)>& done) {
  constexpr TimeNs kMaxWait = 5'000'000;  // re-service at least every 5 ms
  const TimeNs deadline = now() + timeout_ns;
  for (;;) {
    const TimeNs t = now();
    pump(t);
    if (done(t)) return true;
    if (bus_failed_ || t >= deadline) return false;
    bus_.wait_readable(std::min(kMaxWait, deadline - t));
  }
}

std::string StartupLink::download(SdoClient& sdo, std::uint16_t index, std::uint8_t sub,
                                  std::uint32_t value, std::uint8_t size) {
  if (!sdo.start_download(now(), bus_, index, sub, value, size)) return sdo.describe();
  run_until(kNsPerSecond * 60, [&](TimeNs t) {
    sdo.step(t, bus_);
    return sdo.state() != SdoClient::State::kBusy;
  });
  if (sdo.state() == SdoClient::State::kDone) return "";
  if (sdo.state() == SdoClient::State::kBusy) return "bus read error during " + sdo.describe();
  return sdo.describe();
}

std::string StartupLink::upload(SdoClient& sdo, std::uint16_t index, std::uint8_t sub,
                                std::uint32_t& value) {
  if (!sdo.start_upload(now(), bus_, index, sub)) return sdo.describe();
  run_until(kNsPerSecond * 60, [&](TimeNs t) {
    sdo.step(t, bus_);
    return sdo.state() != SdoClient::State::kBusy;
  });
  if (sdo.state() == SdoClient::State::kDone) {
    value = sdo.value();
    return "";
  }
  if (sdo.state() == SdoClient::State::kBusy) return "bus read error during " + sdo.describe();
  return sdo.describe();
}

}  // namespace craned::drivers::canopen
