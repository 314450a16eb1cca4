// CAN frame helpers, error-frame decoding, the bus-health tracker and drain_bus().
#include <gtest/gtest.h>

#include <vector>

#include "craned/drivers/canopen/error_frame.hpp"
#include "craned/drivers/canopen/socketcan.hpp"
#include "craned/drivers/canopen/virtual_bus.hpp"

namespace craned::drivers::canopen {
namespace {

TEST(CanFrame, FlagsAndCobId) {
  CanFrame f = make_frame(0x181, {1, 2, 3});
  EXPECT_TRUE(f.is_standard_data());
  EXPECT_EQ(f.cob_id(), 0x181);
  EXPECT_EQ(f.len, 3);
  f.can_id |= kCanRtrFlag;
  EXPECT_TRUE(f.is_rtr());
  EXPECT_FALSE(f.is_standard_data());
  f.can_id = kCanEffFlag | 0x181;
  EXPECT_TRUE(f.is_extended());
  EXPECT_FALSE(f.is_standard_data());
  f.can_id = kCanErrFlag | kErrBusOff;
  EXPECT_TRUE(f.is_error());
  EXPECT_FALSE(f.is_standard_data());
}

TEST(CanFrame, MakeFrameKeepsAtMostEightBytes) {
  const CanFrame f = make_frame(0x7FF, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10});
  EXPECT_EQ(f.len, 8);
  EXPECT_EQ(f.data[7], 8);
}

TEST(CanFrame, LittleEndianHelpers) {
  std::uint8_t b[4] = {};
  put_u32(b, 0x12345678);
  EXPECT_EQ(b[0], 0x78);
  EXPECT_EQ(b[3], 0x12);
  EXPECT_EQ(get_u32(b), 0x12345678U);
  put_u16(b, 0xFFFE);
  EXPECT_EQ(get_i16(b), -2);
  put_u32(b, 0xFFFFFFFF);
  EXPECT_EQ(get_i32(b), -1);
}

TEST(ErrorFrame, BusOff) {
  const auto e = decode_error_frame(make_error_frame(kErrBusOff));
  ASSERT_TRUE(e);
  EXPECT_TRUE(e->bus_off);
  EXPECT_FALSE(e->restarted);
  EXPECT_FALSE(e->error_passive);
}

TEST(ErrorFrame, ErrorPassiveFromControllerStatus) {
  const auto rx = decode_error_frame(make_error_frame(kErrCrtl, kCrtlRxPassive));
  const auto tx = decode_error_frame(make_error_frame(kErrCrtl, kCrtlTxPassive));
  const auto warn = decode_error_frame(make_error_frame(kErrCrtl, kCrtlTxWarning));
  ASSERT_TRUE(rx && tx && warn);
  EXPECT_TRUE(rx->error_passive);
  EXPECT_TRUE(tx->error_passive);
  EXPECT_FALSE(warn->error_passive);
  EXPECT_TRUE(warn->error_warning);
}

TEST(ErrorFrame, ControllerStatusIgnoredWithoutCrtlClass) {
  // data[1] means something only with the CRTL class bit.
  const auto e = decode_error_frame(make_error_frame(kErrProt, kCrtlRxPassive));
  ASSERT_TRUE(e);
  EXPECT_FALSE(e->error_passive);
  EXPECT_TRUE(e->protocol);
}

TEST(ErrorFrame, OverflowRestartedAndCounters) {
  const auto e = decode_error_frame(
      make_error_frame(kErrCrtl | kErrRestarted | kErrCnt, kCrtlRxOverflow, 12, 200));
  ASSERT_TRUE(e);
  EXPECT_TRUE(e->controller_overflow);
  EXPECT_TRUE(e->restarted);
  EXPECT_TRUE(e->has_counters);
  EXPECT_EQ(e->tx_error_count, 12);
  EXPECT_EQ(e->rx_error_count, 200);
}

TEST(ErrorFrame, RejectsDataFramesAndWrongLength) {
  EXPECT_FALSE(decode_error_frame(make_frame(0x040, {0, 0, 0, 0, 0, 0, 0, 0})));
  CanFrame short_err = make_error_frame(kErrBusOff);
  short_err.len = 7;
  EXPECT_FALSE(decode_error_frame(short_err));
}

TEST(ErrorFrame, UsefulMaskLeavesOutBusErrorsAndArbitration) {
  EXPECT_EQ(kUsefulErrorMask & kErrBusError, 0U);
  EXPECT_EQ(kUsefulErrorMask & kErrLostArb, 0U);
  EXPECT_EQ(kUsefulErrorMask,
            0x001U | 0x004U | 0x008U | 0x010U | 0x020U | 0x040U | 0x100U | 0x200U);
}

TEST(BusHealth, BusOffLatchesUntilRestart) {
  BusHealth h;
  EXPECT_FALSE(h.bus_off());
  EXPECT_TRUE(h.on_error_frame(make_error_frame(kErrBusOff)));
  EXPECT_TRUE(h.bus_off());
  EXPECT_TRUE(h.on_error_frame(make_error_frame(kErrCrtl, kCrtlActive)));
  EXPECT_TRUE(h.bus_off()) << "only a restart ends bus-off";
  EXPECT_TRUE(h.on_error_frame(make_error_frame(kErrRestarted)));
  EXPECT_FALSE(h.bus_off());
  EXPECT_EQ(h.bus_off_count(), 1U);
  EXPECT_EQ(h.restart_count(), 1U);
}

TEST(BusHealth, ErrorPassiveAndBackToActive) {
  BusHealth h;
  h.on_error_frame(make_error_frame(kErrCrtl, kCrtlTxPassive));
  EXPECT_TRUE(h.error_passive());
  h.on_error_frame(make_error_frame(kErrCrtl, kCrtlActive));
  EXPECT_FALSE(h.error_passive());
}

TEST(BusHealth, CountsOverflowsAndMalformed) {
  BusHealth h;
  h.on_error_frame(make_error_frame(kErrCrtl, kCrtlRxOverflow));
  h.on_error_frame(make_error_frame(kErrCrtl, kCrtlTxOverflow));
  CanFrame bad = make_error_frame(kErrBusOff);
  bad.len = 2;
  EXPECT_FALSE(h.on_error_frame(bad));
  EXPECT_FALSE(h.on_error_frame(make_frame(0x123, {})));
  EXPECT_EQ(h.overflow_count(), 2U);
  EXPECT_EQ(h.malformed_error_frames(), 2U);
  EXPECT_FALSE(h.bus_off()) << "a malformed frame must not count as bus-off";
}

TEST(SocketCan, OpenFailsWithAClearMessage) {
  // On a host without kernel CAN socket() fails; with CAN the interface does
  // not exist. Either way: an exception naming the interface.
  try {
    (void)SocketCanBus::open("nocan7", SocketCanOptions{});
    FAIL() << "opening a missing interface must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nocan7"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)SocketCanBus::open("an-interface-name-too-long", SocketCanOptions{}),
               std::runtime_error);
  EXPECT_THROW((void)SocketCanBus::open("", SocketCanOptions{}), std::runtime_error);
}

}  // namespace
}  // namespace craned::drivers::canopen

namespace craned::drivers::canopen {
namespace {

TEST(VirtualBus, QueueOverflowCountsDrops) {
  VirtualCanNetwork net;
  VirtualCanEndpoint& a = net.endpoint();
  VirtualCanEndpoint& b = net.endpoint();
  for (std::size_t i = 0; i < VirtualCanEndpoint::kQueueCapacity + 5; ++i)
    a.send(make_frame(0x100, {}));
  EXPECT_EQ(b.counters().rx_dropped, 5U);
  EXPECT_EQ(b.queued(), VirtualCanEndpoint::kQueueCapacity);
}

TEST(VirtualBus, ExactIdFilterRejectsRtrAndExtended) {
  VirtualCanNetwork net;
  VirtualCanEndpoint& a = net.endpoint();
  VirtualCanEndpoint& b = net.endpoint();
  b.set_filter({0x181}, false);
  a.send(make_frame(0x181, {1}));
  CanFrame rtr = make_frame(0x181, {});
  rtr.can_id |= kCanRtrFlag;
  a.send(rtr);
  CanFrame ext = make_frame(0x181, {});
  ext.can_id |= kCanEffFlag;
  a.send(ext);
  a.send(make_frame(0x182, {}));
  a.send(make_error_frame(kErrBusOff));
  EXPECT_EQ(b.queued(), 1U);
}

}  // namespace
}  // namespace craned::drivers::canopen

namespace craned::drivers::canopen {
namespace {

TEST(SocketCanRead, AcceptsOnlyCanMtuAndCanFdMtu) {
  std::uint8_t buf[72] = {};
  buf[0] = 0x81;  // can_id 0x181, little-endian
  buf[1] = 0x01;
  buf[4] = 3;  // len
  buf[8] = 0xAA;
  CanFrame f;
  ASSERT_EQ(decode_raw_read(buf, 16, false, f), RxStatus::kFrame);
  EXPECT_EQ(f.can_id, 0x181U);
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(f.data[0], 0xAA);
  EXPECT_EQ(decode_raw_read(buf, 72, false, f), RxStatus::kFrame)
      << "an FD-sized read with 3 bytes";
  for (long n : {0L, 8L, 15L, 17L, 71L}) {
    EXPECT_EQ(decode_raw_read(buf, n, false, f), RxStatus::kMalformed) << n << " bytes";
  }
  EXPECT_EQ(decode_raw_read(buf, 16, true, f), RxStatus::kMalformed) << "truncated";
  buf[4] = 9;
  EXPECT_EQ(decode_raw_read(buf, 16, false, f), RxStatus::kMalformed) << "len 9 in a classic frame";
  buf[4] = 64;
  EXPECT_EQ(decode_raw_read(buf, 72, false, f), RxStatus::kMalformed) << "a 64-byte CAN FD payload";
}

}  // namespace
}  // namespace craned::drivers::canopen

namespace craned::drivers::canopen {
namespace {

/// A bus that answers receive() from a script of statuses (then kEmpty),
/// stamps each frame with the `now` it was given, and counts the calls.
class ScriptedBus final : public CanBus {
 public:
  explicit ScriptedBus(std::vector<RxStatus> script) : script_(std::move(script)) {}
  TxStatus send(const CanFrame&) override { return TxStatus::kOk; }
  RxStatus receive(TimeNs now, CanFrame& out) override {
    const std::size_t i = calls++;
    if (i >= script_.size()) return RxStatus::kEmpty;
    if (script_[i] == RxStatus::kFrame) {
      out = make_frame(static_cast<std::uint16_t>(0x180 + i), {});
      out.stamp_ns = now;
    }
    return script_[i];
  }
  bool wait_readable(TimeNs) override { return false; }
  const BusCounters& counters() const override { return counters_; }
  std::size_t calls = 0;

 private:
  std::vector<RxStatus> script_;
  BusCounters counters_;
};

constexpr RxStatus kF = RxStatus::kFrame;
constexpr RxStatus kM = RxStatus::kMalformed;

TEST(DrainBus, HandsOutFramesInOrderSkipsMalformedAndStopsWhenEmpty) {
  ScriptedBus bus({kF, kM, kF, kM, kF});
  std::vector<std::uint16_t> ids;
  const DrainResult r = drain_bus(bus, 777, 100, [&](const CanFrame& f) {
    EXPECT_EQ(f.stamp_ns, 777);
    ids.push_back(f.cob_id());
  });
  EXPECT_EQ(ids, (std::vector<std::uint16_t>{0x180, 0x182, 0x184}));
  EXPECT_EQ(r.malformed, 2);
  EXPECT_FALSE(r.read_error);
  EXPECT_EQ(bus.calls, 6U) << "five reads, then the kEmpty that ends the drain";
}

TEST(DrainBus, EveryReadCountsTowardsTheBound) {
  ScriptedBus bus({kM, kM, kF, kF, kF, kF});
  int frames = 0;
  const DrainResult r = drain_bus(bus, 0, 4, [&](const CanFrame&) { ++frames; });
  EXPECT_EQ(frames, 2);
  EXPECT_EQ(r.malformed, 2);
  EXPECT_EQ(bus.calls, 4U);
}

TEST(DrainBus, StopsAtAReadError) {
  ScriptedBus bus({kF, RxStatus::kError, kF});
  int frames = 0;
  const DrainResult r = drain_bus(bus, 0, 100, [&](const CanFrame&) { ++frames; });
  EXPECT_TRUE(r.read_error);
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(bus.calls, 2U) << "no read after the error";
}

TEST(DrainBus, PassesErrorFramesOn) {
  VirtualCanNetwork net;
  VirtualCanEndpoint& a = net.endpoint();
  a.inject(make_error_frame(kErrBusOff));
  a.inject(make_frame(0x181, {1}));
  BusHealth health;
  int data = 0;
  (void)drain_bus(a, 0, 10, [&](const CanFrame& f) {
    if (f.is_error()) {
      health.on_error_frame(f);
    } else {
      ++data;
    }
  });
  EXPECT_TRUE(health.bus_off());
  EXPECT_EQ(data, 1);
  EXPECT_EQ(a.queued(), 0U);
}

}  // namespace
}  // namespace craned::drivers::canopen
