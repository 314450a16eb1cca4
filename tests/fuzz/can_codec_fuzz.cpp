// libFuzzer target: every CANopen decoder on arbitrary frames.
// The input is a sequence of 13-byte records: can_id (4, little-endian,
// flags included), len (1, taken as is: may exceed 8), data (8).
// Decoders must reject what is malformed and never crash or read out of
// bounds. The whole input is also given to decode_raw_read() as one socket read.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "craned/drivers/canopen/cia402.hpp"
#include "craned/drivers/canopen/cia406.hpp"
#include "craned/drivers/canopen/emcy.hpp"
#include "craned/drivers/canopen/error_frame.hpp"
#include "craned/drivers/canopen/nmt.hpp"
#include "craned/drivers/canopen/sdo.hpp"
#include "craned/drivers/canopen/sim/object_dictionary.hpp"
#include "craned/drivers/canopen/socketcan.hpp"
#include "craned/drivers/canopen/virtual_bus.hpp"

using namespace craned::drivers::canopen;

namespace {
constexpr std::size_t kRecord = 13;

CanFrame frame_from(const std::uint8_t* p) {
  CanFrame f;
  std::memcpy(&f.can_id, p, 4);
  f.len = p[4];
  if (f.len > kCanMaxDlen)
    f.len = kCanMaxDlen;  // CanFrame's invariant: the bus rejects longer reads
  std::memcpy(f.data.data(), p + 5, 8);
  return f;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  VirtualCanNetwork net;
  VirtualCanEndpoint& bus = net.endpoint();
  SdoClient sdo(5, 1'000'000);
  BusHealth health;
  HeartbeatConsumer hb(5, 100'000'000);
  hb.start(0, 100'000'000);
  sim::ObjectDictionary od;
  od.add(0x6060, 0, 0, 1);
  od.add(0x6041, 0, 0x27, 2, sim::Access::kRead);
  od.add(0x1016, 1, 0, 4, sim::Access::kWrite);
  EncoderScaling enc;
  enc.zero_offset_counts = 100;
  RatePlausibility plaus(5.0, 0.003);
  craned::drivers::TimeNs t = 0;

  // The size check of a raw socket read, on the whole input.
  {
    CanFrame raw;
    if (decode_raw_read(data, static_cast<long>(size), false, raw) == RxStatus::kFrame &&
        raw.len > kCanMaxDlen) {
      __builtin_trap();
    }
  }

  for (std::size_t off = 0; off + kRecord <= size; off += kRecord) {
    const CanFrame f = frame_from(data + off);
    t += 1'000'000;
    (void)decode_error_frame(f);
    health.on_error_frame(f);
    (void)decode_nmt(f);
    for (std::uint8_t node : {std::uint8_t{1}, std::uint8_t{5}, std::uint8_t{127}}) {
      (void)decode_heartbeat(f, node);
      if (auto e = decode_emcy(f, node)) (void)emcy_text(e->code);
    }
    hb.on_frame(f);
    (void)hb.status(t);
    // Keep a transfer running so that replies are parsed, alternating kinds.
    if (sdo.state() != SdoClient::State::kBusy) {
      if (off % 2 == 0) {
        sdo.start_upload(t, bus, 0x6061, 0);
      } else {
        sdo.start_download(t, bus, 0x6060, 0, f.data[0], 1);
      }
    }
    sdo.on_frame(f);
    sdo.step(t, bus);
    if (sdo.state() == SdoClient::State::kFailed) (void)sdo.describe();
    CanFrame req = f;
    req.can_id = (f.can_id & ~kCanSffMask) | (0x600 + 3);
    (void)od.serve_sdo(req, 3);
    if (f.len >= 2) (void)decode_statusword(get_u16(f.data.data()));
    if (f.len >= 4) {
      const double th = enc.angle_rad(get_u32(f.data.data()));
      (void)plaus.check(t, th);
    }
  }
  return 0;
}
