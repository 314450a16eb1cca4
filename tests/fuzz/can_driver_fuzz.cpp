// libFuzzer target: the CiA 402 drive and CiA 406 encoder drivers, started
// against the simulated devices, then fed arbitrary frames on their buses
// between RT cycles. Input records as in can_codec_fuzz.cpp, plus a first
// byte per record choosing the receiver (bit 0) and whether a cycle runs
// (bit 1). Checks the driver's invariants: an enabled drive has no fault
// code; kFault always carries a fault code; nothing crashes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "../canopen/bench.hpp"

using namespace craned::drivers::canopen;
using craned::drivers::DriveFeedback;
using craned::drivers::DriveState;

namespace {
constexpr std::size_t kRecord = 14;

CanFrame frame_from(const std::uint8_t* p) {
  CanFrame f;
  std::memcpy(&f.can_id, p, 4);
  f.len = p[4] > kCanMaxDlen ? kCanMaxDlen : p[4];
  std::memcpy(f.data.data(), p + 5, 8);
  return f;
}

void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  testing::Bench bench;
  Cia402Drive drive(bench.env());
  drive.configure(testing::test_drive_config());
  check(drive.activate(bench.now()).ok);
  VirtualCanEndpoint* drive_bus = bench.driver_bus;
  Cia406Encoder enc(bench.env());
  enc.configure(testing::test_encoder_config());
  check(enc.activate(bench.now()).ok);
  VirtualCanEndpoint* enc_bus = bench.driver_bus;

  for (std::size_t off = 0; off + kRecord <= size; off += kRecord) {
    const std::uint8_t ctl = data[off];
    const CanFrame f = frame_from(data + off + 1);
    (ctl & 1 ? enc_bus : drive_bus)->inject(f);
    if (ctl & 2) {
      bench.advance(10'000'000);
      drive.command_force(bench.now(), static_cast<double>(static_cast<std::int8_t>(ctl)));
    }
    if (ctl == 0xFF) drive.fault_reset(bench.now());
    const DriveFeedback fb = drive.read(bench.now());
    check(fb.state != DriveState::kEnabled || fb.fault_code == 0);
    check((fb.state == DriveState::kFault) == (fb.fault_code != 0));
    (void)enc.read(bench.now());
  }
  return 0;
}
