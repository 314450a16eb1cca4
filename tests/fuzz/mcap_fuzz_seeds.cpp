// mcap_fuzz_seeds DIR: writes the seed corpus of mcap_reader_fuzz into DIR:
// small valid files (uncompressed, zstd, empty) written by McapWriter, and
// broken ones: truncated (inside a chunk, before the summary), CRC-broken
// (a chunk, the summary), wrong-length records, an absurd length, unknown
// opcodes and a message outside any chunk; a zstd-compressed attachment
// (craned/record/attachment.hpp), valid, with a corrupt frame and with a
// size that differs from its metadata. Each under 20000 bytes (tools/fuzz
// runs with -max_len=20000). Checked in as tests/fuzz/mcap_reader_corpus.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "craned/record/attachment.hpp"
#include "craned/record/mcap.hpp"

using namespace craned::record::mcap;
using Bytes = std::vector<std::uint8_t>;

namespace {

Bytes sample(Compression c, int messages) {
  Bytes out;
  WriterOptions o;
  o.compression = c;
  o.chunk_size_bytes = 700;
  McapWriter w(o);
  w.open_memory(&out);
  const std::uint16_t s = w.add_schema("test.S", "jsonschema", "{\"type\":\"object\"}");
  const std::uint16_t a = w.add_channel(s, "/a", "json", {{"k", "v"}});
  const std::uint16_t b = w.add_channel(s, "/b", "json");
  w.write_metadata("craned.recording", {{"start_time_unix_ns", "1735689600000000000"}});
  const std::string text = "config: 1\n";
  w.write_attachment("craned.yaml", "application/yaml", 0, 1,
                     {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()});
  for (int i = 0; i < messages; ++i) {
    const std::string data = "{\"x_m\":" + std::to_string(0.25 * i) + ",\"nan\":\"NaN\"}";
    w.write_message(i % 3 == 0 ? b : a, static_cast<std::uint32_t>(i), 1000 + 50 * i, 1000 + 50 * i,
                    data);
  }
  w.close();
  return out;
}

/// A small file with one compressed attachment; `corrupt` flips a byte of
/// its zstd frame (the record's CRC stays right: the decoder must notice),
/// `size_delta` changes the size its metadata gives.
Bytes compressed_attachment(bool corrupt, int size_delta) {
  Bytes out;
  McapWriter w;
  w.open_memory(&out);
  std::string text;
  for (int i = 0; i < 200; ++i) text += "v_mps: " + std::to_string(0.01 * i) + "\n";
  craned::record::StoredAttachment a =
      craned::record::compress_attachment("safe-distance.yaml", "application/yaml", text, 3);
  if (corrupt) a.data[a.data.size() / 2] ^= 0x5A;
  a.metadata["size"] = std::to_string(static_cast<long>(text.size()) + size_delta);
  w.write_metadata(craned::record::kAttachmentMetadataName, a.metadata);
  w.write_attachment(a.name, a.media_type, 0, 1,
                     {reinterpret_cast<const std::uint8_t*>(a.data.data()), a.data.size()});
  w.close();
  return out;
}

void put_u64(Bytes& b, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

Bytes record(std::uint8_t op, const Bytes& content) {
  Bytes r{op};
  put_u64(r, content.size());
  r.insert(r.end(), content.begin(), content.end());
  return r;
}

void save(const std::filesystem::path& dir, const std::string& name, const Bytes& b) {
  if (b.size() >= 20000) {
    std::fprintf(stderr, "mcap_fuzz_seeds: %s is %zu bytes, over 20000\n", name.c_str(), b.size());
    std::exit(1);
  }
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  std::printf("%s %zu bytes\n", name.c_str(), b.size());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: mcap_fuzz_seeds DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  const Bytes none = sample(Compression::kNone, 40);
  const Bytes zstd = sample(Compression::kZstd, 60);
  save(dir, "valid_none", none);
  save(dir, "valid_zstd", zstd);
  save(dir, "valid_empty", sample(Compression::kNone, 0));

  const McapReader r = McapReader::open(memory_source(zstd));
  const ChunkIndex& last = r.chunk_indexes().back();
  save(dir, "truncated_in_chunk",
       Bytes(zstd.begin(),
             zstd.begin() + static_cast<long>(last.chunk_start_offset + last.chunk_length / 2)));
  save(dir, "truncated_before_summary",
       Bytes(zstd.begin(), zstd.begin() + static_cast<long>(r.data_end_offset())));

  const McapReader rn = McapReader::open(memory_source(none));
  Bytes crc_chunk = none;
  const ChunkIndex& first = rn.chunk_indexes().front();
  crc_chunk[first.chunk_start_offset + first.chunk_length - 3] ^= 0x20;
  save(dir, "crc_broken_chunk", crc_chunk);
  Bytes crc_summary = none;
  crc_summary[rn.footer().summary_start + 20] ^= 0x01;
  save(dir, "crc_broken_summary", crc_summary);

  Bytes wrong_length = none;  // the first Schema record's length + 3
  wrong_length[8 + 9 + 4 + rn.header().profile.size() + 4 + rn.header().library.size() + 1] += 3;
  save(dir, "wrong_length_schema", wrong_length);
  Bytes absurd(none.begin(), none.begin() + static_cast<long>(first.chunk_start_offset));
  absurd.push_back(0x06);
  put_u64(absurd, ~0ull - 7);
  absurd.insert(absurd.end(), 40, 0);
  save(dir, "absurd_chunk_length", absurd);

  Bytes hand(std::begin(kMagic), std::end(kMagic));
  auto add = [&](const Bytes& rec) { hand.insert(hand.end(), rec.begin(), rec.end()); };
  add(record(0x01, {0, 0, 0, 0, 3, 0, 0, 0, 'r', 'a', 'w'}));
  add(record(0x80, {1, 2, 3}));
  add(record(0x03, {1, 0, 1, 0, 0, 0, 's', 0, 0, 0, 0, 0, 0, 0, 0}));
  add(record(0x04, {1, 0, 1, 0, 2, 0, 0, 0, '/', 't', 4, 0, 0, 0, 'j', 's', 'o', 'n', 0, 0, 0, 0}));
  Bytes msg{1, 0, 0, 0, 0, 0};
  put_u64(msg, 5);
  put_u64(msg, 5);
  msg.insert(msg.end(), {'{', '}'});
  add(record(0x05, msg));
  add(record(0x10, {}));
  save(dir, "hand_unknown_opcodes_no_footer", hand);
  save(dir, "attachment_zstd", compressed_attachment(false, 0));
  save(dir, "attachment_zstd_corrupt", compressed_attachment(true, 0));
  save(dir, "attachment_zstd_wrong_size", compressed_attachment(false, 7));
  return 0;
}
