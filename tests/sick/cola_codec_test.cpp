// CoLa A framer, numbers and LMDscandata parser.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "craned/drivers/sick/cola.hpp"
#include "telegram_builder.hpp"

namespace craned::drivers::sick {
namespace {

using test::build;
using test::TelegramSpec;

constexpr double kDeg = std::numbers::pi / 180.0;

// ---------------------------------------------------------------------------
// Framer

struct Collected {
  Framer framer;
  std::vector<std::string> frames;
  explicit Collected(std::size_t max = 64) : framer(max) {}
  void feed(std::string_view bytes) {
    framer.feed(std::span<const char>(bytes.data(), bytes.size()),
                [this](std::string_view p) { frames.emplace_back(p); });
  }
};

TEST(ColaFramer, OneTelegramInOneRead) {
  Collected c;
  c.feed("\x02sAN Run 1\x03");
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], "sAN Run 1");
  EXPECT_EQ(c.framer.stats().frames, 1u);
  EXPECT_EQ(c.framer.stats().junk_bytes, 0u);
}

TEST(ColaFramer, TelegramSplitAcrossReads) {
  Collected c;
  const std::string t = "\x02sRA STlms 7 0\x03";
  for (char ch : t) {
    EXPECT_TRUE(c.frames.empty());
    c.feed(std::string_view(&ch, 1));
  }
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], "sRA STlms 7 0");
}

TEST(ColaFramer, SeveralTelegramsInOneReadAndOneLeftOpen) {
  Collected c;
  c.feed(
      "\x02"
      "A 1\x03\x02"
      "B 2\x03\x02"
      "C");
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_TRUE(c.framer.in_frame());
  c.feed(" 3\x03");
  ASSERT_EQ(c.frames.size(), 3u);
  EXPECT_EQ(c.frames[0], "A 1");
  EXPECT_EQ(c.frames[1], "B 2");
  EXPECT_EQ(c.frames[2], "C 3");
}

TEST(ColaFramer, JunkBeforeAndBetweenIsCounted) {
  Collected c;
  c.feed(
      "xy\x03\x02"
      "A\x03"
      "junk\x02"
      "B\x03");
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(c.frames[0], "A");
  EXPECT_EQ(c.frames[1], "B");
  EXPECT_EQ(c.framer.stats().junk_bytes, 3u + 4u);  // a lone ETX is junk too
}

TEST(ColaFramer, NoEtxBeforeTheBoundIsOversizedAndDiscarded) {
  Collected c(8);
  c.feed(
      "\x02"
      "0123456789ABCDEF");  // 16 bytes > 8 and no ETX
  EXPECT_TRUE(c.frames.empty());
  EXPECT_EQ(c.framer.stats().oversized_frames, 1u);
  c.feed("more\x03\x02ok\x03");  // the rest of the oversized frame is skipped
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], "ok");
  EXPECT_EQ(c.framer.stats().junk_bytes, 0u);
}

TEST(ColaFramer, FrameExactlyAtTheBoundIsAccepted) {
  Collected c(8);
  c.feed(
      "\x02"
      "01234567\x03");
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], "01234567");
  c.feed(
      "\x02"
      "012345678\x03");
  EXPECT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.framer.stats().oversized_frames, 1u);
}

TEST(ColaFramer, OversizedFrameResyncsOnTheNextStx) {
  Collected c(4);
  c.feed(
      "\x02"
      "toolong\x02"
      "ok\x03");
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], "ok");
}

TEST(ColaFramer, StxInsideAFrameDropsThePartialOne) {
  Collected c;
  c.feed(
      "\x02"
      "lost its etx\x02"
      "sAN Run 1\x03");
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], "sAN Run 1");
  EXPECT_EQ(c.framer.stats().truncated_frames, 1u);
}

TEST(ColaFramer, ResetDropsAPartialTelegram) {
  Collected c;
  c.feed("\x02half");
  c.framer.reset();
  c.feed(" of it\x03\x02whole\x03");
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], "whole");
}

TEST(ColaFramer, EmptyTelegram) {
  Collected c;
  c.feed("\x02\x03");
  ASSERT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(c.frames[0], "");
}

// ---------------------------------------------------------------------------
// Tokens and numbers

TEST(ColaTokens, SplitsOnRunsOfSpaces) {
  Tokens t("  sAN  Run 1 ");
  EXPECT_EQ(t.next().value(), "sAN");
  EXPECT_EQ(t.next().value(), "Run");
  EXPECT_FALSE(t.at_end());
  EXPECT_EQ(t.next().value(), "1");
  EXPECT_TRUE(t.at_end());
  EXPECT_FALSE(t.next().has_value());
}

TEST(ColaNumbers, UnsignedHexAndDecimal) {
  EXPECT_EQ(parse_uint("1F4"), 500u);
  EXPECT_EQ(parse_uint("+500"), 500u);
  EXPECT_EQ(parse_uint("0"), 0u);
  EXPECT_EQ(parse_uint("-0"), 0u);
  EXPECT_EQ(parse_uint("FFFFFFFF"), 0xFFFFFFFFu);
  EXPECT_FALSE(parse_uint("100000000"));  // 33 bits
  EXPECT_FALSE(parse_uint("-1"));
  EXPECT_FALSE(parse_uint(""));
  EXPECT_FALSE(parse_uint("+"));
  EXPECT_FALSE(parse_uint("0x1F"));
  EXPECT_FALSE(parse_uint("12G4"));
  EXPECT_FALSE(parse_uint("+12A"));
  EXPECT_FALSE(parse_uint("DIST1"));
}

TEST(ColaNumbers, SignedHexIsTwosComplement) {
  EXPECT_EQ(parse_int("FFF92230"), -450000);
  EXPECT_EQ(parse_int("-450000"), -450000);
  EXPECT_EQ(parse_int("+450000"), 450000);
  EXPECT_EQ(parse_int("6DDD0"), 450000);
  EXPECT_EQ(parse_int("-2147483648"), -2147483647 - 1);
  EXPECT_FALSE(parse_int("+2147483648"));
  EXPECT_FALSE(parse_int("-2147483649"));
  EXPECT_FALSE(parse_int("1FFFFFFFF"));
}

TEST(ColaNumbers, FloatHex) {
  EXPECT_EQ(parse_float_hex("3F800000"), 1.0f);
  EXPECT_EQ(parse_float_hex("40000000"), 2.0f);
  EXPECT_EQ(parse_float_hex("00000000"), 0.0f);
  EXPECT_EQ(parse_float_hex("0"), 0.0f);
  EXPECT_EQ(parse_float_hex("BF800000"), -1.0f);
  EXPECT_FALSE(parse_float_hex("3F8000000"));  // 9 digits
  EXPECT_FALSE(parse_float_hex("+1"));
  EXPECT_FALSE(parse_float_hex("3F80000Z"));
}

// ---------------------------------------------------------------------------
// LMDscandata

struct Parsed {
  ScanParseError error;
  ScanTelegram meta;
  RangeScan scan;
};

Parsed parse(const std::string& payload, ScanParseOptions options = {}) {
  Parsed p;
  p.error = parse_scandata(payload, options, p.meta, p.scan);
  return p;
}

TEST(ColaScanData, RealFormatTelegram) {
  // As an LMS111 sends it (sRA: the answer to a polled sRN LMDscandata),
  // shortened to five beams.
  const std::string t =
      "sRA LMDscandata 1 1 89A27F 0 0 343 347 27477BA9 2747813B 0 0 7 0 0 1388 168 0 1 DIST1 "
      "3F800000 00000000 FFF92230 1388 5 0 1F4 +600 3E8 BB8 0 0 0 0 0 0";
  const Parsed p = parse(t);
  ASSERT_FALSE(p.error) << to_string(p.error.code) << " at " << p.error.field;
  EXPECT_EQ(p.meta.version, 1u);
  EXPECT_EQ(p.meta.serial_number, 0x89A27Fu);
  EXPECT_TRUE(p.meta.status_ok());
  EXPECT_EQ(p.meta.telegram_counter, 0x343u);
  EXPECT_EQ(p.meta.scan_counter, 0x347u);
  EXPECT_EQ(p.meta.time_since_startup_us, 0x27477BA9u);
  EXPECT_DOUBLE_EQ(p.meta.scan_frequency_hz, 50.0);
  EXPECT_DOUBLE_EQ(p.meta.measurement_frequency_hz, 36000.0);
  EXPECT_EQ(p.meta.start_angle_e4deg, -450000);
  EXPECT_EQ(p.meta.angle_step_e4deg, 5000u);
  EXPECT_FALSE(p.meta.has_rssi);

  EXPECT_TRUE(p.scan.header.valid);
  ASSERT_EQ(p.scan.count, 5);
  // -45 deg in the device's convention, whose x axis is at +90 deg.
  EXPECT_NEAR(p.scan.angle_start_rad, -135.0 * kDeg, 1e-6);
  EXPECT_NEAR(p.scan.angle_step_rad, 0.5 * kDeg, 1e-7);
  EXPECT_EQ(p.scan.range_m[0], 0.0f);  // no echo stays 0, never "far"
  EXPECT_FLOAT_EQ(p.scan.range_m[1], 0.5f);
  EXPECT_FLOAT_EQ(p.scan.range_m[2], 0.6f);  // "+600" is decimal
  EXPECT_FLOAT_EQ(p.scan.range_m[3], 1.0f);
  EXPECT_FLOAT_EQ(p.scan.range_m[4], 3.0f);
}

TEST(ColaScanData, MinimalTelegramWithoutTail) {
  TelegramSpec s;
  s.tail = "";
  const Parsed p = parse(build(s));
  ASSERT_FALSE(p.error) << p.error.field;
  EXPECT_EQ(p.scan.count, 5);
}

TEST(ColaScanData, XAxisAngleOption) {
  ScanParseOptions o;
  o.x_axis_angle_deg = 0.0;
  const Parsed p = parse(build({}), o);
  ASSERT_FALSE(p.error);
  EXPECT_NEAR(p.scan.angle_start_rad, -45.0 * kDeg, 1e-6);
}

TEST(ColaScanData, DecimalStartAngleAndStep) {
  TelegramSpec s;
  s.start_angle = "+100000";  // 10 deg
  s.angle_step = "+2500";     // 0.25 deg
  const Parsed p = parse(build(s));
  ASSERT_FALSE(p.error);
  EXPECT_NEAR(p.scan.angle_start_rad, (10.0 - 90.0) * kDeg, 1e-6);
  EXPECT_NEAR(p.scan.angle_step_rad, 0.25 * kDeg, 1e-7);
  s.start_angle = "-450000";
  EXPECT_NEAR(parse(build(s)).scan.angle_start_rad, -135.0 * kDeg, 1e-6);
}

TEST(ColaScanData, ScaleAndOffset) {
  TelegramSpec s;
  s.scale = "40000000";   // 2.0
  s.offset = "41200000";  // 10.0 mm
  s.ranges = {"64", "0", "+1000"};
  const Parsed p = parse(build(s));
  ASSERT_FALSE(p.error);
  ASSERT_EQ(p.scan.count, 3);
  EXPECT_FLOAT_EQ(p.scan.range_m[0], 0.210f);  // 100 * 2 + 10 mm
  EXPECT_EQ(p.scan.range_m[1], 0.0f);          // no echo, whatever the offset
  EXPECT_FLOAT_EQ(p.scan.range_m[2], 2.010f);
}

TEST(ColaScanData, BadScaleIsRejected) {
  TelegramSpec s;
  s.scale = "00000000";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadValue);
  s.scale = "7FC00000";  // NaN
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadValue);
  s.scale = "3F800000";
  s.offset = "7F800000";  // +inf
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadValue);
}

TEST(ColaScanData, Rssi16BitChannelFollowing) {
  TelegramSpec s;
  s.channels16 = "2";
  s.after_dist1 = "RSSI1 3F800000 00000000 FFF92230 1388 5 0 C8 C8 C8 C8";
  const Parsed p = parse(build(s));
  ASSERT_FALSE(p.error) << p.error.field;
  EXPECT_TRUE(p.meta.has_rssi);
  EXPECT_EQ(p.scan.count, 5);
  EXPECT_FLOAT_EQ(p.scan.range_m[4], 3.0f);
}

TEST(ColaScanData, Rssi8BitChannelInTheTail) {
  TelegramSpec s;
  s.tail = "1 RSSI1 3F800000 00000000 FFF92230 1388 5 0 C8 C8 C8 C8 0 0 0 0 0";
  const Parsed p = parse(build(s));
  ASSERT_FALSE(p.error) << p.error.field;
  EXPECT_TRUE(p.meta.has_rssi);
}

TEST(ColaScanData, RssiChannelWithWrongCountIsRejected) {
  TelegramSpec s;
  s.channels16 = "2";
  s.after_dist1 = "RSSI1 3F800000 00000000 FFF92230 1388 6 0 C8 C8 C8 C8";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kCountMismatch);
}

TEST(ColaScanData, DeviceNameWithASpaceInTheTail) {
  TelegramSpec s;
  s.tail = "0 0 1 B not defined 0 0 0";  // TiM5xx: name "not defined" (11 chars)
  const Parsed p = parse(build(s));
  ASSERT_FALSE(p.error) << p.error.field;
}

TEST(ColaScanData, EncoderTokensAreSkipped) {
  TelegramSpec s;
  s.encoders = "1 1A2B +0";
  const Parsed p = parse(build(s));
  ASSERT_FALSE(p.error) << p.error.field;
  EXPECT_EQ(p.meta.encoders, 1u);
  EXPECT_EQ(p.scan.count, 5);
  EXPECT_FLOAT_EQ(p.scan.range_m[1], 0.5f);

  s.encoders = "2 1A2B 0";  // announces two encoders, carries one
  EXPECT_TRUE(parse(build(s)).error);
  s.encoders = "9";  // more than any device has
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadValue);
}

TEST(ColaScanData, CountLargerThanTheValues) {
  TelegramSpec s;
  s.count = "6";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kCountMismatch);
  s.tail = "";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kCountMismatch);
}

TEST(ColaScanData, CountSmallerThanTheValues) {
  TelegramSpec s;
  s.count = "4";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kCountMismatch);
  s.tail = "";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kCountMismatch);
  // The worst case: the extra values are zeros that look like the tail.
  s = TelegramSpec{};
  s.ranges = {"1F4", "1F4", "0"};
  s.count = "2";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kCountMismatch);
}

TEST(ColaScanData, TooManyBeams) {
  TelegramSpec s;
  s.count = test::hex(static_cast<std::size_t>(RangeScan::kMaxBeams) + 1);
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kTooManyBeams);
}

TEST(ColaScanData, JunkTokens) {
  TelegramSpec s;
  s.ranges = {"1F4", "12G4", "1F4"};
  Parsed p = parse(build(s));
  EXPECT_EQ(p.error.code, ScanError::kBadNumber);
  EXPECT_STREQ(p.error.field, "range value");

  s = TelegramSpec{};
  s.status = "zz 0";
  p = parse(build(s));
  EXPECT_EQ(p.error.code, ScanError::kBadNumber);
  EXPECT_STREQ(p.error.field, "device status");

  s = TelegramSpec{};
  s.start_angle = "1.5";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadNumber);

  s = TelegramSpec{};
  s.tail = "0 0 0 0 0 0 extra";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kCountMismatch);
}

TEST(ColaScanData, EveryTruncationOfTheHeaderIsAnError) {
  const std::string t = build({});
  Tokens tokens(t);
  std::vector<std::string_view> all;
  while (const auto tok = tokens.next()) all.push_back(*tok);
  // Cut after every token up to the last range value (index 30); from 31 on
  // the remainder is the optional tail and a cut there is still an error
  // unless the tail is whole.
  for (std::size_t keep = 0; keep < all.size(); ++keep) {
    std::string cut;
    for (std::size_t i = 0; i < keep; ++i) cut += (i ? " " : "") + std::string(all[i]);
    const Parsed p = parse(cut);
    const bool whole_minimal = keep == all.size() - 6;  // ends right after the ranges
    if (whole_minimal) {
      EXPECT_FALSE(p.error) << "keep " << keep;
    } else {
      EXPECT_TRUE(p.error) << "keep " << keep << ": '" << cut << "'";
    }
  }
}

TEST(ColaScanData, MissingFieldNamesTheField) {
  const Parsed p = parse("sSN LMDscandata 1 1 89A27F 0 0 343");
  EXPECT_EQ(p.error.code, ScanError::kMissingField);
  EXPECT_STREQ(p.error.field, "scan counter");
}

TEST(ColaScanData, BadDeviceStatusParsesButIsInvalid) {
  TelegramSpec s;
  s.status = "0 1";
  const Parsed p = parse(build(s));
  ASSERT_FALSE(p.error);
  EXPECT_FALSE(p.meta.status_ok());
  EXPECT_FALSE(p.scan.header.valid);
}

TEST(ColaScanData, ChannelChecks) {
  TelegramSpec s;
  s.channel = "DIST2";  // second echo only, no DIST1
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadChannel);
  s.channel = "FOO12";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadChannel);
  s.channel = "DIST1";
  s.channels16 = "0";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadChannel);
  s.channels16 = "1";
  s.angle_step = "0";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kBadValue);
}

TEST(ColaScanData, NotScanData) {
  EXPECT_EQ(parse("sRA STlms 7 0").error.code, ScanError::kNotScanData);
  EXPECT_EQ(parse("").error.code, ScanError::kNotScanData);
  EXPECT_EQ(parse("sSN").error.code, ScanError::kNotScanData);
  TelegramSpec s;
  s.type = "sEA";
  EXPECT_EQ(parse(build(s)).error.code, ScanError::kNotScanData);
  EXPECT_TRUE(is_scandata(build({})));
  EXPECT_FALSE(is_scandata("sEA LMDscandata 1"));
}

TEST(ColaReplies, ParseReply) {
  auto r = parse_reply("sAN SetAccessMode 1");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->type, "sAN");
  EXPECT_EQ(r->name, "SetAccessMode");
  EXPECT_EQ(r->value, 1u);
  r = parse_reply("sFA 5");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->type, "sFA");
  EXPECT_EQ(r->value, 5u);
  r = parse_reply("sRA STlms 7 0 8 00:00:00");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->value, 7u);
  EXPECT_FALSE(parse_reply("hello"));
  EXPECT_FALSE(parse_reply(""));
}

}  // namespace
}  // namespace craned::drivers::sick
