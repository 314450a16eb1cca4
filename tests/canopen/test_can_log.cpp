// The candump -l log of the CANopen transport: the line format (as can-utils
// writes it), the parser and its errors, LoggedCanBus over the virtual bus,
// and the drivers' can_log key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "bench.hpp"
#include "craned/config/config_reader.hpp"
#include "craned/drivers/canopen/can_log.hpp"
#include "craned/drivers/canopen/cia402_drive.hpp"
#include "craned/drivers/canopen/cia406_encoder.hpp"

namespace craned::drivers::canopen {
namespace {

CanLogRecord record(std::int64_t t_ns, std::uint32_t id, std::initializer_list<std::uint8_t> b) {
  CanLogRecord r;
  r.realtime_ns = t_ns;
  r.can_id = id;
  for (std::uint8_t x : b) r.data[r.len++] = x;
  return r;
}

constexpr std::int64_t kT = 1'700'000'000'123'456'789;  // ns; 1700000000.123456 s in the log

TEST(CandumpFormat, StandardIdWithEightBytes) {
  EXPECT_EQ(format_candump_line(record(kT, 0x181, {1, 2, 3, 4, 5, 6, 7, 8}), "vcan0"),
            "(1700000000.123456) vcan0 181#0102030405060708");
}

TEST(CandumpFormat, StandardIdsHaveThreeUpperCaseDigits) {
  EXPECT_EQ(format_candump_line(record(kT, 0x00A, {0xAB, 0xcd}), "can0"),
            "(1700000000.123456) can0 00A#ABCD");
  EXPECT_EQ(format_candump_line(record(kT, 0x7FF, {}), "can0"), "(1700000000.123456) can0 7FF#");
}

TEST(CandumpFormat, ExtendedIdsHaveEightDigitsWithoutTheFlag) {
  EXPECT_EQ(format_candump_line(record(kT, kCanEffFlag | 0x1234ABCD, {0x00}), "can0"),
            "(1700000000.123456) can0 1234ABCD#00");
  EXPECT_EQ(format_candump_line(record(kT, kCanEffFlag | 0x5, {}), "can0"),
            "(1700000000.123456) can0 00000005#");
}

TEST(CandumpFormat, EveryDlcFromZeroToEight) {
  std::string expected_data;
  for (std::uint8_t len = 0; len <= 8; ++len) {
    CanLogRecord r = record(kT, 0x602, {});
    for (std::uint8_t i = 0; i < len; ++i) r.data[r.len++] = static_cast<std::uint8_t>(0x10 + i);
    EXPECT_EQ(format_candump_line(r, "vcan0"), "(1700000000.123456) vcan0 602#" + expected_data)
        << "len " << int{len};
    char hex[3];
    std::snprintf(hex, sizeof hex, "%02X", 0x10 + len);
    expected_data += hex;
  }
}

TEST(CandumpFormat, RemoteFramesAndErrorFrames) {
  CanLogRecord rtr = record(kT, kCanRtrFlag | 0x702, {});
  EXPECT_EQ(format_candump_line(rtr, "can0"), "(1700000000.123456) can0 702#R");
  rtr.len = 1;
  EXPECT_EQ(format_candump_line(rtr, "can0"), "(1700000000.123456) can0 702#R1");
  CanLogRecord ext_rtr = record(kT, kCanEffFlag | kCanRtrFlag | 0x1ABCDE, {});
  ext_rtr.len = 8;
  EXPECT_EQ(format_candump_line(ext_rtr, "can0"), "(1700000000.123456) can0 001ABCDE#R8");
  // An error frame: CAN_ERR_FLAG stays in the 8-digit id (linux/can/error.h: 0x40 = bus-off).
  EXPECT_EQ(format_candump_line(record(kT, kCanErrFlag | 0x40, {0, 0, 0, 0, 0, 0, 0, 0}), "can0"),
            "(1700000000.123456) can0 20000040#0000000000000000");
}

TEST(CandumpFormat, TheTimeHasTenAndSixDigits) {
  EXPECT_EQ(format_candump_line(record(1'000'999, 0x80, {}), "vcan0"),
            "(0000000000.001000) vcan0 080#")
      << "microseconds truncated, seconds zero-padded to 10 digits";
}

void expect_same(const CanLogRecord& a, const CanLogRecord& b, const std::string& what) {
  EXPECT_EQ(a.can_id, b.can_id) << what;
  EXPECT_EQ(a.len, b.len) << what;
  if ((a.can_id & kCanRtrFlag) == 0) {
    for (std::size_t i = 0; i < a.len; ++i)
      EXPECT_EQ(a.data[i], b.data[i]) << what << " byte " << i;
  }
  EXPECT_EQ(a.realtime_ns / 1000, b.realtime_ns / 1000) << what << ": the log keeps microseconds";
}

TEST(CandumpParse, RoundTripOfRandomFrames) {
  std::mt19937 rng(406);
  for (int k = 0; k < 2000; ++k) {
    CanLogRecord r;
    r.realtime_ns =
        std::uniform_int_distribution<std::int64_t>(0, 4'000'000'000LL * 1'000'000'000LL)(rng);
    const int kind = static_cast<int>(rng() % 4);
    if (kind == 0) r.can_id = rng() & kCanSffMask;
    if (kind == 1) r.can_id = kCanEffFlag | (rng() & kCanEffMask);
    if (kind == 2)
      r.can_id =
          kCanRtrFlag | ((rng() % 2) ? kCanEffFlag | (rng() & kCanEffMask) : rng() & kCanSffMask);
    if (kind == 3) r.can_id = kCanErrFlag | (rng() & 0x1FF);
    r.len = static_cast<std::uint8_t>(rng() % 9);
    for (std::size_t i = 0; i < r.len; ++i) r.data[i] = static_cast<std::uint8_t>(rng());
    const std::string line = format_candump_line(r, "vcan0");
    const CandumpLine back = parse_candump_line(line, 1);
    EXPECT_EQ(back.iface, "vcan0");
    expect_same(r, back.record, line);
    EXPECT_EQ(format_candump_line(back.record, back.iface), line);
  }
}

TEST(CandumpParse, AcceptsWhatCandumpWritesAndDotSeparators) {
  const CandumpLine l = parse_candump_line("(1436509052.249713) vcan0 44C#2B.4E.E5.37\r", 7);
  EXPECT_EQ(l.realtime_ns, 1'436'509'052'249'713'000LL);
  EXPECT_EQ(l.record.can_id, 0x44CU);
  ASSERT_EQ(l.record.len, 4);
  EXPECT_EQ(l.record.data[3], 0x37);
  const CandumpLine lower = parse_candump_line("(1.000001)  can1   1abcdef0#ff", 1);
  EXPECT_EQ(lower.record.can_id, kCanEffFlag | 0x1ABCDEF0U);
  EXPECT_EQ(lower.record.data[0], 0xFF);
}

std::string parse_error(const std::string& line, std::size_t n = 12) {
  try {
    parse_candump_line(line, n);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(CandumpParse, BadLinesNameTheLineNumberTheTextAndWhy) {
  struct Case {
    const char* line;
    const char* why;
  };
  const Case cases[] = {
      {"", "expected '('"},
      {"1700000000.123456 vcan0 181#00", "expected '('"},
      {"(1700000000) vcan0 181#00", "SECONDS.MICROSECONDS"},
      {"(1700000000.12345) vcan0 181#00", "6 digits"},
      {"(1700000000.123456)vcan0 181#00", "blank after the time"},
      {"(1700000000.123456) vcan0", "interface and the frame"},
      {"(1700000000.123456) vcan0 18100", "no '#'"},
      {"(1700000000.123456) vcan0 18G#00", "not hexadecimal"},
      {"(1700000000.123456) vcan0 1810#00", "3 (standard) or 8 (extended)"},
      {"(1700000000.123456) vcan0 800#00", "above 0x7FF"},
      {"(1700000000.123456) vcan0 A0000001#00", "EFF/RTR"},
      {"(1700000000.123456) vcan0 C0000001#00", "above 0x1FFFFFFF"},
      {"(1700000000.123456) vcan0 181#012", "odd number"},
      {"(1700000000.123456) vcan0 181#0102030405060708090A", "more than 8 data bytes"},
      {"(1700000000.123456) vcan0 181#zz", "not hexadecimal"},
      {"(1700000000.123456) vcan0 181##1AABB", "CAN FD"},
      {"(1700000000.123456) vcan0 181#R9", "ID#R0..ID#R8"},
      {"(1700000000.123456) vcan0 181#00 T", "after the frame"},
      {"(1700000000.123456) averyveryverylongname 181#00", "longer than 15"},
  };
  for (const Case& c : cases) {
    const std::string err = parse_error(c.line);
    EXPECT_NE(err.find("candump line 12: '" + std::string(c.line) + "'"), std::string::npos)
        << c.line << " -> " << err;
    EXPECT_NE(err.find(c.why), std::string::npos) << c.line << " -> " << err;
  }
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("craned-can-log-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

TEST(CandumpParse, ReadLogNamesTheFileAndTheBadLine) {
  const std::string path = temp_path("bad.log");
  {
    std::ofstream out(path);
    out << "(1700000000.000001) vcan0 181#01\n\n(1700000000.000002) vcan0 181#0\n";
  }
  try {
    read_candump_log(path);
    ADD_FAILURE() << "a bad third line was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path + ": candump line 3: '(1700000000.000002) vcan0 181#0'"),
              std::string::npos)
        << what;
  }
  EXPECT_THROW(read_candump_log(path + ".missing"), std::runtime_error);
  std::filesystem::remove(path);
}

TEST(LoggedCanBus, LogsEverySentAndReceivedFrameInOrder) {
  const std::string path = temp_path("bus.log");
  VirtualCanNetwork net;
  VirtualCanEndpoint* raw = nullptr;
  VirtualCanEndpoint& peer = net.endpoint();
  std::uint64_t frames = 0;
  {
    LoggedCanBus bus(net.borrowed_endpoint(&raw), "vcan0", path);
    net.set_now(5'000'000);
    ASSERT_EQ(bus.send(make_frame(0x602, {0x40, 0x01, 0x60, 0x00})), TxStatus::kOk);
    ASSERT_EQ(peer.send(make_frame(0x582, {0x43, 0x01, 0x60, 0x00, 0x00, 0x10, 0x00, 0x00})),
              TxStatus::kOk);
    CanFrame f;
    for (int i = 0; i < 300; ++i) {
      CanFrame tpdo = make_frame(0x182, {});
      tpdo.len = static_cast<std::uint8_t>(i % 9);
      for (std::size_t b = 0; b < tpdo.len; ++b) tpdo.data[b] = static_cast<std::uint8_t>(i + b);
      ASSERT_EQ(peer.send(tpdo), TxStatus::kOk);
    }
    while (bus.receive(net.now(), f) == RxStatus::kFrame) ++frames;
    EXPECT_EQ(frames, 301U);
    const CanLogCounters c = bus.log_counters();
    EXPECT_EQ(c.queued, 302U);
    EXPECT_EQ(c.dropped, 0U);
  }  // the destructor writes what is queued and closes the file
  const std::vector<CandumpLine> lines = read_candump_log(path);
  ASSERT_EQ(lines.size(), 302U);
  EXPECT_EQ(lines[0].record.can_id, 0x602U) << "the send first";
  EXPECT_EQ(lines[0].record.len, 4);
  EXPECT_EQ(lines[1].record.can_id, 0x582U);
  for (int i = 0; i < 300; ++i) {
    const CanLogRecord& r = lines[static_cast<std::size_t>(i) + 2].record;
    ASSERT_EQ(r.can_id, 0x182U);
    ASSERT_EQ(r.len, i % 9);
    for (std::size_t b = 0; b < r.len; ++b) ASSERT_EQ(r.data[b], static_cast<std::uint8_t>(i + b));
    EXPECT_EQ(lines[static_cast<std::size_t>(i) + 2].iface, "vcan0");
  }
  for (std::size_t i = 1; i < lines.size(); ++i) {
    EXPECT_GE(lines[i].realtime_ns, lines[i - 1].realtime_ns) << "line " << i + 1;
  }
  std::filesystem::remove(path);
}

TEST(LoggedCanBus, AnUnwritableFileIsAClearError) {
  VirtualCanNetwork net;
  try {
    LoggedCanBus bus(net.borrowed_endpoint(), "vcan0", "/nonexistent-dir/x.log");
    ADD_FAILURE() << "opened a file in a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("can_log '/nonexistent-dir/x.log': cannot open"),
              std::string::npos)
        << e.what();
  }
}

TEST(LoggedCanBus, AFailedWriteIsCountedNotFatal) {
  // Linux's /dev/full makes every write fail with ENOSPC; without it the
  // test cannot make a write fail, and says so instead of skipping.
  ASSERT_TRUE(std::filesystem::exists("/dev/full")) << "this test needs Linux's /dev/full";
  VirtualCanNetwork net;
  LoggedCanBus bus(net.borrowed_endpoint(), "vcan0", "/dev/full", true);
  ASSERT_EQ(bus.send(make_frame(0x80, {})), TxStatus::kOk) << "the frame still goes out";
  for (int i = 0; i < 200 && !bus.log_counters().write_error; ++i) usleep(5000);
  EXPECT_TRUE(bus.log_counters().write_error);
  EXPECT_EQ(bus.log_counters().written, 0U);
}

// ------------------------------------------------------------------ the drivers' can_log key

const char* kEncoderYaml = "interface: vcan0\nnode_id: 2\nsteps_per_rev: 4096\n";

TEST(CanLogKey, TheEncoderAndTheDriveReadIt) {
  auto r = config::MapReader::from_string(std::string(kEncoderYaml) + "can_log: /tmp/a.log\n",
                                          "encoder.yaml");
  EXPECT_EQ(read_cia406_config(r).can_log, "/tmp/a.log");
  auto none = config::MapReader::from_string(kEncoderYaml, "encoder.yaml");
  EXPECT_EQ(read_cia406_config(none).can_log, "") << "absent: no log";
  auto drive = config::MapReader::from_string(
      "interface: can0\nnode_id: 1\nmode: cst\ndrum_radius_m: 0.05\ngear_ratio: 10\n"
      "rated_torque_nm: 0.5\ncounts_per_motor_rev: 4096\ncan_log: drive.log\n",
      "drive.yaml");
  EXPECT_EQ(read_cia402_config(drive, 0.05).can_log, "drive.log");
}

TEST(CanLogKey, AnEmptyOrNonTextValueNamesTheKey) {
  for (const char* bad : {"can_log: \"\"\n", "can_log: [a, b]\n"}) {
    auto r = config::MapReader::from_string(std::string(kEncoderYaml) + bad, "encoder.yaml");
    try {
      read_cia406_config(r);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("can_log"), std::string::npos) << e.what();
    }
  }
}

TEST(CanLogKey, TheEncoderLogsEveryPositionFrameItDecoded) {
  const std::string path = temp_path("encoder.log");
  testing::Bench bench{false, true};
  Cia406Encoder enc{bench.env()};
  Cia406Config cfg = testing::test_encoder_config();
  cfg.can_log = path;
  enc.configure(cfg);
  ASSERT_TRUE(enc.activate(bench.now()).ok);
  bench.theta_rad = 0.02;
  bench.cycles(20, [&](TimeNs t) { (void)enc.read(t); });
  ASSERT_TRUE(enc.can_log_counters().has_value());
  const std::uint64_t samples = enc.counters().samples;
  enc.deactivate(bench.now());
  EXPECT_FALSE(enc.can_log_counters().has_value()) << "closed with the bus";
  const auto lines = read_candump_log(path);
  std::uint64_t tpdo = 0, nmt = 0, sdo_req = 0, sdo_resp = 0;
  for (const auto& l : lines) {
    const std::uint32_t id = l.record.can_id;
    tpdo += id == 0x182U;
    nmt += id == 0x000U;
    sdo_req += id == 0x602U;
    sdo_resp += id == 0x582U;
  }
  EXPECT_EQ(tpdo, samples) << "every received position value is in the log";
  EXPECT_GE(samples, 20U);
  EXPECT_EQ(nmt, 3U) << "pre-operational, start, pre-operational at deactivate";
  EXPECT_EQ(sdo_req, 3U) << "0x6001 upload, 0x1800 sub 2 and 0x6200 downloads";
  EXPECT_EQ(sdo_resp, 3U);
  // A second activate appends, so one file holds the driver's whole life.
  enc.configure(cfg);
  ASSERT_TRUE(enc.activate(bench.now()).ok);
  enc.deactivate(bench.now());
  EXPECT_GT(read_candump_log(path).size(), lines.size());
  std::filesystem::remove(path);
}

TEST(CanLogKey, AnUnopenableLogFailsActivateNamingTheFile) {
  testing::Bench bench{false, true};
  Cia406Encoder enc{bench.env()};
  Cia406Config cfg = testing::test_encoder_config();
  cfg.can_log = "/nonexistent-dir/enc.log";
  enc.configure(cfg);
  const Result r = enc.activate(bench.now());
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("/nonexistent-dir/enc.log"), std::string::npos) << r.message;
}

}  // namespace
}  // namespace craned::drivers::canopen
