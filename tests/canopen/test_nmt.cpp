// NMT commands, heartbeat producer/consumer, SYNC, EMCY.
#include <gtest/gtest.h>

#include "craned/drivers/canopen/emcy.hpp"
#include "craned/drivers/canopen/nmt.hpp"
#include "craned/drivers/canopen/virtual_bus.hpp"

namespace craned::drivers::canopen {
namespace {

constexpr TimeNs kMs = 1'000'000;

CanFrame stamped(CanFrame f, TimeNs t) {
  f.stamp_ns = t;
  return f;
}

TEST(Nmt, CommandFrames) {
  const CanFrame f = make_nmt(NmtCommand::kStart, 5);
  EXPECT_EQ(f.cob_id(), 0x000);
  ASSERT_EQ(f.len, 2);
  EXPECT_EQ(f.data[0], 0x01);
  EXPECT_EQ(f.data[1], 5);
  EXPECT_EQ(make_nmt(NmtCommand::kStop, 0).data[0], 0x02);
  EXPECT_EQ(make_nmt(NmtCommand::kEnterPreOperational, 0).data[0], 0x80);
  EXPECT_EQ(make_nmt(NmtCommand::kResetNode, 0).data[0], 0x81);
  EXPECT_EQ(make_nmt(NmtCommand::kResetCommunication, 0).data[0], 0x82);
}

TEST(Nmt, DecodeRejectsMalformed) {
  const auto ok = decode_nmt(make_nmt(NmtCommand::kResetNode, 3));
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->command, NmtCommand::kResetNode);
  EXPECT_EQ(ok->node, 3);
  EXPECT_FALSE(decode_nmt(make_frame(0x000, {0x01})));        // DLC 1
  EXPECT_FALSE(decode_nmt(make_frame(0x000, {0x01, 1, 0})));  // DLC 3
  EXPECT_FALSE(decode_nmt(make_frame(0x000, {0x03, 1})));     // unknown command
  EXPECT_FALSE(decode_nmt(make_frame(0x000, {0x01, 200})));   // node > 127
  EXPECT_FALSE(decode_nmt(make_frame(0x001, {0x01, 1})));     // wrong COB-ID
  CanFrame rtr = make_nmt(NmtCommand::kStart, 1);
  rtr.can_id |= kCanRtrFlag;
  EXPECT_FALSE(decode_nmt(rtr));
  CanFrame ext = make_nmt(NmtCommand::kStart, 1);
  ext.can_id |= kCanEffFlag;
  EXPECT_FALSE(decode_nmt(ext));
}

TEST(Heartbeat, EncodeDecode) {
  const CanFrame f = make_heartbeat(4, NmtState::kOperational);
  EXPECT_EQ(f.cob_id(), 0x704);
  EXPECT_EQ(f.len, 1);
  EXPECT_EQ(decode_heartbeat(f, 4), NmtState::kOperational);
  EXPECT_FALSE(decode_heartbeat(f, 5)) << "another node's heartbeat";
  EXPECT_EQ(decode_heartbeat(make_frame(0x704, {0x7F}), 4), NmtState::kPreOperational);
  EXPECT_EQ(decode_heartbeat(make_frame(0x704, {0x00}), 4), NmtState::kBootUp);
  EXPECT_EQ(decode_heartbeat(make_frame(0x704, {0x04}), 4), NmtState::kStopped);
  EXPECT_FALSE(decode_heartbeat(make_frame(0x704, {0x05, 0}), 4)) << "DLC 2";
  EXPECT_FALSE(decode_heartbeat(make_frame(0x704, {}), 4)) << "DLC 0";
  EXPECT_FALSE(decode_heartbeat(make_frame(0x704, {0x85}), 4)) << "toggle bit / unknown state";
}

TEST(PeriodicTimer, DueOncePerPeriodWithoutBursts) {
  PeriodicTimer t(100 * kMs);
  EXPECT_TRUE(t.due(0));
  EXPECT_FALSE(t.due(50 * kMs));
  EXPECT_TRUE(t.due(100 * kMs));
  // A late step fires once and re-arms from then.
  EXPECT_TRUE(t.due(450 * kMs));
  EXPECT_FALSE(t.due(500 * kMs));
  EXPECT_TRUE(t.due(550 * kMs));
  PeriodicTimer off(0);
  EXPECT_FALSE(off.due(0));
  EXPECT_FALSE(off.due(1'000 * kMs));
}

TEST(HeartbeatProducer, SendsOperationalAtItsPeriod) {
  VirtualCanNetwork net;
  VirtualCanEndpoint& a = net.endpoint();
  HeartbeatProducer p(127, 100 * kMs);
  for (TimeNs t = 0; t < 1'000 * kMs; t += 10 * kMs) EXPECT_EQ(p.step(t, a), TxStatus::kOk);
  ASSERT_EQ(a.sent.size(), 10U);
  EXPECT_EQ(a.sent[0].cob_id(), 0x77F);
  EXPECT_EQ(a.sent[0].data[0], 0x05);
}

TEST(HeartbeatProducer, ReportsSendFailure) {
  VirtualCanNetwork net;
  VirtualCanEndpoint& a = net.endpoint();
  a.fail_sends = TxStatus::kQueueFull;
  HeartbeatProducer p(1, 100 * kMs);
  EXPECT_EQ(p.step(0, a), TxStatus::kQueueFull);
}

TEST(SyncProducer, EmptyFrameOn0x80AndOffWhenZero) {
  VirtualCanNetwork net;
  VirtualCanEndpoint& a = net.endpoint();
  SyncProducer s(10 * kMs);
  for (TimeNs t = 0; t < 100 * kMs; t += kMs) s.step(t, a);
  ASSERT_EQ(a.sent.size(), 10U);
  EXPECT_EQ(a.sent[0].cob_id(), 0x080);
  EXPECT_EQ(a.sent[0].len, 0);
  SyncProducer off(0);
  for (TimeNs t = 0; t < 100 * kMs; t += kMs) off.step(t, a);
  EXPECT_EQ(a.sent.size(), 10U);
}

TEST(HeartbeatConsumer, NeverSeenDeadline) {
  HeartbeatConsumer c(3, 300 * kMs);
  EXPECT_EQ(c.status(0), HeartbeatConsumer::Status::kStopped);
  c.start(1'000 * kMs, 500 * kMs);
  EXPECT_EQ(c.status(1'000 * kMs), HeartbeatConsumer::Status::kWaiting);
  EXPECT_EQ(c.status(1'500 * kMs), HeartbeatConsumer::Status::kWaiting);
  EXPECT_EQ(c.status(1'501 * kMs), HeartbeatConsumer::Status::kNeverSeen)
      << "a node that never speaks must fail even though CiA 301 consumers only arm on the first "
         "heartbeat";
}

TEST(HeartbeatConsumer, AliveThenLost) {
  HeartbeatConsumer c(3, 300 * kMs);
  c.start(0, 500 * kMs);
  EXPECT_TRUE(c.on_frame(stamped(make_heartbeat(3, NmtState::kOperational), 100 * kMs)));
  EXPECT_EQ(c.status(100 * kMs), HeartbeatConsumer::Status::kAlive);
  EXPECT_EQ(c.status(400 * kMs), HeartbeatConsumer::Status::kAlive);
  EXPECT_EQ(c.status(401 * kMs), HeartbeatConsumer::Status::kLost);
  EXPECT_EQ(c.last_state(), NmtState::kOperational);
  // It comes back.
  c.on_frame(stamped(make_heartbeat(3, NmtState::kPreOperational), 450 * kMs));
  EXPECT_EQ(c.status(460 * kMs), HeartbeatConsumer::Status::kAlive);
  EXPECT_EQ(c.last_state(), NmtState::kPreOperational);
}

TEST(HeartbeatConsumer, IgnoresOtherNodesAndCountsMalformedAndBootUps) {
  HeartbeatConsumer c(3, 300 * kMs);
  c.start(0, 500 * kMs);
  EXPECT_FALSE(c.on_frame(stamped(make_heartbeat(4, NmtState::kOperational), 10 * kMs)));
  EXPECT_EQ(c.status(600 * kMs), HeartbeatConsumer::Status::kNeverSeen);
  EXPECT_TRUE(c.on_frame(stamped(make_frame(0x703, {0x05, 0x00}), 10 * kMs)));
  EXPECT_EQ(c.malformed(), 1U);
  EXPECT_EQ(c.status(600 * kMs), HeartbeatConsumer::Status::kNeverSeen)
      << "a malformed heartbeat is not a heartbeat";
  c.on_frame(stamped(make_heartbeat(3, NmtState::kBootUp), 610 * kMs));
  EXPECT_EQ(c.boot_ups(), 1U);
}

TEST(Emcy, DecodeAndEncode) {
  Emcy e;
  e.code = 0x2310;
  e.error_register = 0x03;
  e.vendor = {1, 2, 3, 4, 5};
  const CanFrame f = make_emcy(7, e);
  EXPECT_EQ(f.cob_id(), 0x087);
  ASSERT_EQ(f.len, 8);
  EXPECT_EQ(f.data[0], 0x10);
  EXPECT_EQ(f.data[1], 0x23);
  const auto d = decode_emcy(f, 7);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->code, 0x2310);
  EXPECT_EQ(d->error_register, 0x03);
  EXPECT_EQ(d->vendor[4], 5);
  EXPECT_FALSE(d->is_reset());
  EXPECT_TRUE(decode_emcy(make_emcy(7, Emcy{}), 7)->is_reset());
}

TEST(Emcy, RejectsMalformed) {
  EXPECT_FALSE(decode_emcy(make_frame(0x087, {0x10, 0x23, 0x03}), 7)) << "DLC 3";
  EXPECT_FALSE(decode_emcy(make_emcy(7, Emcy{}), 8)) << "another node";
  CanFrame rtr = make_emcy(7, Emcy{});
  rtr.can_id |= kCanRtrFlag;
  EXPECT_FALSE(decode_emcy(rtr, 7));
}

TEST(Emcy, Texts) {
  EXPECT_STREQ(emcy_text(0x8130), "life guard / heartbeat error");
  EXPECT_STREQ(emcy_text(0x2310), "current");
  EXPECT_STREQ(emcy_text(0xFF01), "device specific");
  EXPECT_STREQ(emcy_text(0x0000), "error reset / no error");
}

}  // namespace
}  // namespace craned::drivers::canopen
