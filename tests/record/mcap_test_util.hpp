// Helpers of the MCAP tests: a sample file written by McapWriter, and raw
// records built by hand (for malformed input the writer never produces).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "craned/record/mcap.hpp"

namespace craned::record::testing {

struct SampleMessage {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::string data;
  bool operator==(const SampleMessage&) const = default;
};

struct Sample {
  std::vector<std::uint8_t> bytes;
  std::vector<SampleMessage> messages;  ///< in write order
  int channels = 0;
};

/// A file with `channels` channels (one schema per two channels), `count`
/// messages of varied size on random channels, log times mostly increasing
/// with some out of order, one metadata record and one attachment.
inline Sample make_sample(mcap::Compression compression, int channels, int count,
                          std::uint64_t chunk_size_bytes, std::uint32_t seed = 7) {
  Sample s;
  s.channels = channels;
  mcap::WriterOptions o;
  o.compression = compression;
  o.chunk_size_bytes = chunk_size_bytes;
  mcap::McapWriter w(o);
  w.open_memory(&s.bytes);
  std::vector<std::uint16_t> ids;
  for (int c = 0; c < channels; ++c) {
    const std::uint16_t schema =
        w.add_schema("test.Schema" + std::to_string(c / 2), "jsonschema",
                     "{\"type\":\"object\",\"title\":\"s" + std::to_string(c / 2) + "\"}");
    ids.push_back(w.add_channel(schema, "/test/topic" + std::to_string(c), "json",
                                {{"index", std::to_string(c)}, {"kind", "test"}}));
  }
  w.write_metadata("test.meta", {{"a", "1"}, {"b", "two"}});
  const std::string text = "attached text";
  w.write_attachment("note.txt", "text/plain", 5, 6,
                     {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
  std::mt19937 rng(seed);
  std::vector<std::uint32_t> seq(channels, 0);
  std::uint64_t t = 1'000'000'000;
  for (int i = 0; i < count; ++i) {
    const int c = static_cast<int>(rng() % static_cast<std::uint32_t>(channels));
    t += rng() % 3'000'000;
    const std::uint64_t log_time = (rng() % 17 == 0) ? t - 2'500'000 : t;  // some out of order
    std::string data = "{\"i\":" + std::to_string(i) + ",\"pad\":\"" +
                       std::string(rng() % 200, static_cast<char>('a' + c % 26)) + "\"}";
    SampleMessage m{ids[c], seq[c]++, log_time, data};
    w.write_message(m.channel, m.sequence, m.log_time, m.log_time, m.data);
    s.messages.push_back(std::move(m));
  }
  w.close();
  return s;
}

/// Hand-made records.
class RawFile {
 public:
  RawFile() { bytes.assign(std::begin(mcap::kMagic), std::end(mcap::kMagic)); }

  static void u16(std::vector<std::uint8_t>& b, std::uint16_t v) {
    for (int i = 0; i < 2; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  static void u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  static void u64(std::vector<std::uint8_t>& b, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  static void str(std::vector<std::uint8_t>& b, const std::string& s) {
    u32(b, static_cast<std::uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
  }
  static std::vector<std::uint8_t> record(std::uint8_t op, const std::vector<std::uint8_t>& c,
                                          std::uint64_t length_override = ~0ull) {
    std::vector<std::uint8_t> r{op};
    u64(r, length_override == ~0ull ? c.size() : length_override);
    r.insert(r.end(), c.begin(), c.end());
    return r;
  }
  static std::vector<std::uint8_t> header() {
    std::vector<std::uint8_t> c;
    str(c, "");
    str(c, "raw");
    return record(0x01, c);
  }
  static std::vector<std::uint8_t> schema(std::uint16_t id) {
    std::vector<std::uint8_t> c;
    u16(c, id);
    str(c, "s");
    str(c, "jsonschema");
    str(c, "{}");
    return record(0x03, c);
  }
  static std::vector<std::uint8_t> channel(std::uint16_t id, std::uint16_t schema) {
    std::vector<std::uint8_t> c;
    u16(c, id);
    u16(c, schema);
    str(c, "/t" + std::to_string(id));
    str(c, "json");
    u32(c, 0);
    return record(0x04, c);
  }
  static std::vector<std::uint8_t> message(std::uint16_t channel, std::uint64_t t,
                                           const std::string& data) {
    std::vector<std::uint8_t> c;
    u16(c, channel);
    u32(c, 0);
    u64(c, t);
    u64(c, t);
    c.insert(c.end(), data.begin(), data.end());
    return record(0x05, c);
  }
  /// An uncompressed chunk of `records` with a correct CRC (or `crc`).
  static std::vector<std::uint8_t> chunk(const std::vector<std::uint8_t>& records,
                                         std::uint64_t start, std::uint64_t end,
                                         std::uint32_t crc_override = 0xFFFFFFFFu) {
    std::vector<std::uint8_t> c;
    u64(c, start);
    u64(c, end);
    u64(c, records.size());
    u32(c, crc_override == 0xFFFFFFFFu ? mcap::crc32(records) : crc_override);
    str(c, "");
    u64(c, records.size());
    c.insert(c.end(), records.begin(), records.end());
    return record(0x06, c);
  }

  RawFile& add(const std::vector<std::uint8_t>& r) {
    bytes.insert(bytes.end(), r.begin(), r.end());
    return *this;
  }
  /// Data End with the CRC of everything so far.
  RawFile& data_end() {
    std::vector<std::uint8_t> c;
    u32(c, mcap::crc32(bytes));
    return add(record(0x0F, c));
  }

  std::vector<std::uint8_t> bytes;
};

}  // namespace craned::record::testing
