// SDO client (expedited up/down, abort, timeout, wrong echo) and the
// simulated SDO server it is tested against elsewhere.
#include <gtest/gtest.h>

#include "craned/drivers/canopen/nmt.hpp"
#include "craned/drivers/canopen/sdo.hpp"
#include "craned/drivers/canopen/sim/object_dictionary.hpp"
#include "craned/drivers/canopen/virtual_bus.hpp"

namespace craned::drivers::canopen {
namespace {

constexpr TimeNs kMs = 1'000'000;

CanFrame reply(std::uint8_t cmd, std::uint16_t index, std::uint8_t sub, std::uint32_t data,
               std::uint8_t node = 5) {
  CanFrame f;
  f.can_id = 0x580 + node;
  f.len = 8;
  f.data[0] = cmd;
  put_u16(&f.data[1], index);
  f.data[3] = sub;
  put_u32(&f.data[4], data);
  return f;
}

struct SdoTest : ::testing::Test {
  VirtualCanNetwork net;
  VirtualCanEndpoint& bus = net.endpoint();
  SdoClient sdo{5, 100 * kMs};
};

TEST_F(SdoTest, DownloadRequestBytes) {
  ASSERT_TRUE(sdo.start_download(0, bus, 0x6060, 0, 10, 1));
  ASSERT_EQ(bus.sent.size(), 1U);
  const CanFrame& f = bus.sent[0];
  EXPECT_EQ(f.cob_id(), 0x605);
  ASSERT_EQ(f.len, 8);
  EXPECT_EQ(f.data[0], 0x2F);
  EXPECT_EQ(get_u16(&f.data[1]), 0x6060);
  EXPECT_EQ(f.data[3], 0);
  EXPECT_EQ(f.data[4], 10);
  EXPECT_EQ(make_sdo_download(5, 0x1017, 0, 100, 2).data[0], 0x2B);
  EXPECT_EQ(make_sdo_download(5, 0x1017, 0, 100, 3).data[0], 0x27);
  EXPECT_EQ(make_sdo_download(5, 0x1016, 1, 0x007F0150, 4).data[0], 0x23);
  EXPECT_EQ(get_u32(&make_sdo_download(5, 0x1017, 0, 0xABCD1234, 2).data[4]), 0x1234U)
      << "masked to 2 bytes";
}

TEST_F(SdoTest, DownloadConfirmed) {
  sdo.start_download(0, bus, 0x6060, 0, 10, 1);
  EXPECT_EQ(sdo.state(), SdoClient::State::kBusy);
  EXPECT_TRUE(sdo.on_frame(reply(0x60, 0x6060, 0, 0)));
  EXPECT_EQ(sdo.state(), SdoClient::State::kDone);
  EXPECT_EQ(sdo.error(), SdoError::kNone);
}

TEST_F(SdoTest, UploadSizes) {
  struct Case {
    std::uint8_t cmd;
    std::uint32_t raw;
    std::uint32_t value;
    std::uint8_t size;
  };
  for (const Case c : {Case{0x4F, 0xFFFFFF0A, 0x0A, 1}, Case{0x4B, 0xFFFF1234, 0x1234, 2},
                       Case{0x47, 0xFF123456, 0x123456, 3}, Case{0x43, 0x12345678, 0x12345678, 4},
                       Case{0x42, 0x12345678, 0x12345678, 4}}) {
    SdoClient s(5, 100 * kMs);
    ASSERT_TRUE(s.start_upload(0, bus, 0x6061, 0));
    EXPECT_EQ(bus.sent.back().data[0], 0x40);
    s.on_frame(reply(c.cmd, 0x6061, 0, c.raw));
    ASSERT_EQ(s.state(), SdoClient::State::kDone) << std::hex << int(c.cmd);
    EXPECT_EQ(s.value(), c.value) << std::hex << int(c.cmd);
    EXPECT_EQ(s.size(), c.size);
  }
}

TEST_F(SdoTest, AbortDecoded) {
  sdo.start_download(0, bus, 0x6060, 0, 42, 1);
  sdo.on_frame(reply(0x80, 0x6060, 0, kSdoAbortBadValue));
  EXPECT_EQ(sdo.state(), SdoClient::State::kFailed);
  EXPECT_EQ(sdo.error(), SdoError::kAborted);
  EXPECT_EQ(sdo.abort_code(), 0x06090030U);
  const std::string d = sdo.describe();
  EXPECT_NE(d.find("0x6060:00"), std::string::npos) << d;
  EXPECT_NE(d.find("0x06090030"), std::string::npos) << d;
  EXPECT_NE(d.find("invalid value"), std::string::npos) << d;
}

TEST_F(SdoTest, AbortTexts) {
  EXPECT_STREQ(sdo_abort_text(kSdoAbortTimeout), "SDO protocol timed out");
  EXPECT_STREQ(sdo_abort_text(kSdoAbortNoObject), "object does not exist in the object dictionary");
  EXPECT_STREQ(sdo_abort_text(kSdoAbortNoSubindex), "sub-index does not exist");
  EXPECT_NE(std::string(sdo_abort_text(kSdoAbortLength)).find("length"), std::string::npos);
  EXPECT_NE(std::string(sdo_abort_text(kSdoAbortDeviceState)).find("device state"),
            std::string::npos);
  EXPECT_STREQ(sdo_abort_text(0x12345678), "unknown abort code");
}

TEST_F(SdoTest, TimeoutSendsAbortToServer) {
  sdo.start_download(0, bus, 0x1017, 0, 100, 2);
  sdo.step(99 * kMs, bus);
  EXPECT_EQ(sdo.state(), SdoClient::State::kBusy);
  sdo.step(100 * kMs, bus);
  EXPECT_EQ(sdo.state(), SdoClient::State::kFailed);
  EXPECT_EQ(sdo.error(), SdoError::kTimeout);
  ASSERT_EQ(bus.sent.size(), 2U);
  const CanFrame& abort = bus.sent[1];
  EXPECT_EQ(abort.cob_id(), 0x605);
  EXPECT_EQ(abort.data[0], 0x80);
  EXPECT_EQ(get_u16(&abort.data[1]), 0x1017);
  EXPECT_EQ(get_u32(&abort.data[4]), kSdoAbortTimeout);
  // A late reply afterwards is counted, not taken.
  EXPECT_TRUE(sdo.on_frame(reply(0x60, 0x1017, 0, 0)));
  EXPECT_EQ(sdo.state(), SdoClient::State::kFailed);
  EXPECT_EQ(sdo.stray_replies(), 1U);
}

TEST_F(SdoTest, WrongEchoIsAnError) {
  sdo.start_download(0, bus, 0x6060, 0, 10, 1);
  sdo.on_frame(reply(0x60, 0x6061, 0, 0));
  EXPECT_EQ(sdo.error(), SdoError::kWrongEcho);
  sdo.start_download(0, bus, 0x1016, 1, 10, 4);
  sdo.on_frame(reply(0x60, 0x1016, 2, 0));
  EXPECT_EQ(sdo.error(), SdoError::kWrongEcho) << "subindex must match too";
}

TEST_F(SdoTest, ProtocolErrors) {
  sdo.start_upload(0, bus, 0x6061, 0);
  sdo.on_frame(reply(0x41, 0x6061, 0, 20));  // segmented upload initiate
  EXPECT_EQ(sdo.error(), SdoError::kProtocol);
  sdo.start_download(0, bus, 0x6060, 0, 10, 1);
  sdo.on_frame(reply(0x43, 0x6060, 0, 0));  // an upload reply to a download
  EXPECT_EQ(sdo.error(), SdoError::kProtocol);
  sdo.start_download(0, bus, 0x6060, 0, 10, 1);
  CanFrame short_reply = reply(0x60, 0x6060, 0, 0);
  short_reply.len = 4;
  sdo.on_frame(short_reply);
  EXPECT_EQ(sdo.error(), SdoError::kProtocol);
  EXPECT_FALSE(sdo.start_download(0, bus, 0x6060, 0, 10, 5)) << "size 5 is not expedited";
}

TEST_F(SdoTest, IgnoresOtherNodesAndBusyStart) {
  sdo.start_download(0, bus, 0x6060, 0, 10, 1);
  EXPECT_FALSE(sdo.on_frame(reply(0x60, 0x6060, 0, 0, 6)));
  EXPECT_EQ(sdo.state(), SdoClient::State::kBusy);
  EXPECT_FALSE(sdo.start_upload(0, bus, 0x6061, 0));
  EXPECT_EQ(sdo.error(), SdoError::kBusy);
  EXPECT_EQ(sdo.state(), SdoClient::State::kBusy) << "the running transfer goes on";
}

TEST_F(SdoTest, SendFailure) {
  bus.fail_sends = TxStatus::kError;
  EXPECT_FALSE(sdo.start_download(0, bus, 0x6060, 0, 10, 1));
  EXPECT_EQ(sdo.error(), SdoError::kSendFailed);
}

TEST(SdoServer, ServesUploadDownloadAndAborts) {
  sim::ObjectDictionary od;
  od.add(0x6060, 0, 0, 1);
  od.add(0x6041, 0, 0x0237, 2, sim::Access::kRead);
  auto up = od.serve_sdo(make_sdo_upload_request(3, 0x6041, 0), 3);
  ASSERT_TRUE(up);
  EXPECT_EQ(up->cob_id(), 0x583);
  EXPECT_EQ(up->data[0], 0x4B);
  EXPECT_EQ(get_u16(&up->data[4]), 0x0237);
  auto down = od.serve_sdo(make_sdo_download(3, 0x6060, 0, 9, 1), 3);
  ASSERT_TRUE(down);
  EXPECT_EQ(down->data[0], 0x60);
  EXPECT_EQ(od.get(0x6060, 0), 9U);
  const auto abort_code = [](const std::optional<CanFrame>& f) {
    return f && f->data[0] == 0x80 ? get_u32(&f->data[4]) : 0U;
  };
  EXPECT_EQ(abort_code(od.serve_sdo(make_sdo_download(3, 0x6041, 0, 1, 2), 3)), kSdoAbortReadOnly);
  EXPECT_EQ(abort_code(od.serve_sdo(make_sdo_download(3, 0x6060, 0, 1, 2), 3)), kSdoAbortLength);
  EXPECT_EQ(abort_code(od.serve_sdo(make_sdo_upload_request(3, 0x2000, 0), 3)), kSdoAbortNoObject);
  EXPECT_EQ(abort_code(od.serve_sdo(make_sdo_upload_request(3, 0x6060, 1), 3)),
            kSdoAbortNoSubindex);
  EXPECT_FALSE(od.serve_sdo(make_sdo_upload_request(4, 0x6060, 0), 3)) << "another node's request";
}

}  // namespace
}  // namespace craned::drivers::canopen
