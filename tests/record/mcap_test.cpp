// McapWriter / McapReader / recover(): round trips, indexes, statistics,
// CRCs, malformed input and recovery of files cut short.
#include "craned/record/mcap.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "craned/record/attachment.hpp"
#include "mcap_test_util.hpp"

namespace craned::record {
namespace {

using mcap::Compression;
using mcap::McapError;
using mcap::McapReader;
using testing::make_sample;
using testing::RawFile;
using testing::Sample;
using testing::SampleMessage;

std::vector<SampleMessage> read_all(const McapReader& r) {
  std::vector<SampleMessage> out;
  r.for_each_message([&](const mcap::MessageView& m) {
    EXPECT_EQ(m.log_time, m.publish_time);
    out.push_back({m.channel->id, m.sequence, m.log_time,
                   std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size())});
  });
  return out;
}

McapReader open_memory(const std::vector<std::uint8_t>& bytes, mcap::ReaderOptions o = {}) {
  return McapReader::open(mcap::memory_source(bytes), o);
}

TEST(McapCrc32, MatchesTheStandardCheckValueAndChains) {
  const std::string s = "123456789";
  EXPECT_EQ(mcap::crc32(0, s.data(), s.size()), 0xCBF43926u);  // CRC-32/ISO-HDLC check value
  EXPECT_EQ(mcap::crc32(0, nullptr, 0), 0u);
  std::vector<std::uint8_t> bytes(1000);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 131 + 7);
  for (std::size_t cut : {0u, 1u, 7u, 8u, 9u, 500u, 999u, 1000u}) {
    const std::uint32_t chained =
        mcap::crc32(mcap::crc32(0, bytes.data(), cut), bytes.data() + cut, bytes.size() - cut);
    EXPECT_EQ(chained, mcap::crc32(bytes)) << cut;
  }
}

class McapRoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(McapRoundTrip, ManyChannelsAndMessagesReadBackThroughTheSummary) {
  const Sample s = make_sample(GetParam(), 12, 3000, 8 * 1024);
  const McapReader r = open_memory(s.bytes);
  EXPECT_EQ(r.header().profile, "");
  EXPECT_EQ(r.header().library.rfind("craned ", 0), 0u) << r.header().library;

  ASSERT_EQ(r.schemas().size(), 6u);
  for (const auto& [id, schema] : r.schemas()) {
    EXPECT_EQ(schema.id, id);
    EXPECT_EQ(schema.encoding, "jsonschema");
    EXPECT_EQ(schema.name, "test.Schema" + std::to_string(id - 1));
  }
  ASSERT_EQ(r.channels().size(), 12u);
  for (const auto& [id, ch] : r.channels()) {
    EXPECT_EQ(ch.topic, "/test/topic" + std::to_string(id - 1));
    EXPECT_EQ(ch.message_encoding, "json");
    EXPECT_EQ(ch.schema_id, (id - 1) / 2 + 1);
    EXPECT_EQ(ch.metadata.at("index"), std::to_string(id - 1));
    EXPECT_EQ(ch.metadata.at("kind"), "test");
  }

  // Every message, in write order (chunks are in file order), bit for bit.
  EXPECT_EQ(read_all(r), s.messages);

  // Statistics as counted here.
  ASSERT_TRUE(r.statistics().has_value());
  const mcap::Statistics& st = *r.statistics();
  EXPECT_EQ(st.message_count, s.messages.size());
  EXPECT_EQ(st.schema_count, 6);
  EXPECT_EQ(st.channel_count, 12u);
  EXPECT_EQ(st.attachment_count, 1u);
  EXPECT_EQ(st.metadata_count, 1u);
  EXPECT_EQ(st.chunk_count, r.chunk_indexes().size());
  EXPECT_GT(st.chunk_count, 20u);
  std::map<std::uint16_t, std::uint64_t> counts;
  std::uint64_t lo = ~0ull, hi = 0;
  for (const SampleMessage& m : s.messages) {
    ++counts[m.channel];
    lo = std::min(lo, m.log_time);
    hi = std::max(hi, m.log_time);
  }
  EXPECT_EQ(st.channel_message_counts, counts);
  EXPECT_EQ(st.message_start_time, lo);
  EXPECT_EQ(st.message_end_time, hi);

  // Chunk indexes: compression as asked, in file order, covering their
  // messages' times; message indexes right after each chunk.
  std::uint64_t previous_end = 0;
  for (const mcap::ChunkIndex& ci : r.chunk_indexes()) {
    EXPECT_EQ(ci.compression, to_string(GetParam()));
    EXPECT_GE(ci.chunk_start_offset, previous_end);
    EXPECT_EQ(ci.message_index_offsets.begin()->second, ci.chunk_start_offset + ci.chunk_length);
    previous_end = ci.chunk_start_offset + ci.chunk_length + ci.message_index_length;
    if (GetParam() == Compression::kZstd) {
      EXPECT_LT(ci.compressed_size, ci.uncompressed_size);
    } else {
      EXPECT_EQ(ci.compressed_size, ci.uncompressed_size);
    }
  }
  EXPECT_EQ(previous_end, r.data_end_offset());

  // The data CRC, every message index entry, the statistics recount.
  EXPECT_NO_THROW(r.validate());

  ASSERT_EQ(r.metadata_indexes().size(), 1u);
  const mcap::Metadata md = r.read_metadata(r.metadata_indexes()[0]);
  EXPECT_EQ(md.name, "test.meta");
  EXPECT_EQ(md.metadata, (mcap::KeyValueMap{{"a", "1"}, {"b", "two"}}));
  ASSERT_EQ(r.attachment_indexes().size(), 1u);
  const mcap::Attachment a = r.read_attachment(r.attachment_indexes()[0]);
  EXPECT_EQ(a.name, "note.txt");
  EXPECT_EQ(a.media_type, "text/plain");
  EXPECT_EQ(a.log_time, 5u);
  EXPECT_EQ(a.create_time, 6u);
  EXPECT_EQ(std::string(a.data.begin(), a.data.end()), "attached text");
  EXPECT_NE(a.crc, 0u);

  // The summary offsets name each group of the summary.
  std::set<std::uint8_t> groups;
  for (const mcap::SummaryOffset& so : r.summary_offsets()) groups.insert(so.group_opcode);
  EXPECT_EQ(groups, (std::set<std::uint8_t>{0x03, 0x04, 0x0B, 0x0D, 0x0A, 0x08}));

  // The same file read record by record: same messages, Data End reached.
  std::vector<SampleMessage> scanned;
  const mcap::RecoveryReport rep =
      mcap::recover(*mcap::memory_source(s.bytes), [&](const mcap::MessageView& m) {
        scanned.push_back(
            {m.channel->id, m.sequence, m.log_time, std::string(m.data.begin(), m.data.end())});
      });
  EXPECT_TRUE(rep.reached_data_end) << rep.stop_reason;
  EXPECT_EQ(rep.stop_reason, "");
  EXPECT_EQ(scanned, s.messages);
  EXPECT_EQ(rep.chunks.size(), r.chunk_indexes().size());
  EXPECT_EQ(rep.metadata.size(), 1u);
  EXPECT_EQ(rep.attachments.size(), 1u);
  EXPECT_EQ(rep.channel_message_counts, counts);
  EXPECT_EQ(rep.valid_bytes, r.data_end_offset() + 13);
}

TEST_P(McapRoundTrip, ReadsFromAFile) {
  const Sample s = make_sample(GetParam(), 3, 200, 2048);
  const auto path = std::filesystem::path(::testing::TempDir()) /
                    ("roundtrip_" + std::string(to_string(GetParam())) + ".mcap");
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(s.bytes.data()),
             static_cast<std::streamsize>(s.bytes.size()));
  const McapReader r = McapReader::open(path);
  EXPECT_EQ(read_all(r), s.messages);
  EXPECT_NO_THROW(r.validate());
  const mcap::RecoveryReport rep = mcap::recover(path);
  EXPECT_TRUE(rep.reached_data_end);
  EXPECT_EQ(rep.message_count, s.messages.size());
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(Compression, McapRoundTrip,
                         ::testing::Values(Compression::kNone, Compression::kZstd),
                         [](const auto& p) {
                           return p.param == Compression::kZstd ? "zstd" : "none";
                         });

TEST(McapWriter, WritesToAFileWhatItWritesToMemory) {
  const auto path = std::filesystem::path(::testing::TempDir()) / "writer_file.mcap";
  std::vector<std::uint8_t> memory;
  for (int pass = 0; pass < 2; ++pass) {
    mcap::WriterOptions o;
    o.chunk_size_bytes = 1500;
    o.sync_each_chunk = pass == 0;
    mcap::McapWriter w(o);
    if (pass == 0)
      w.open(path);
    else
      w.open_memory(&memory);
    const auto ch = w.add_channel(w.add_schema("s", "jsonschema", "{}"), "/a", "json");
    for (int i = 0; i < 300; ++i)
      w.write_message(ch, i, 10 * i, 10 * i, "{\"v\":" + std::to_string(i) + "}");
    w.write_metadata("m", {{"k", "v"}});
    w.close();
    w.close();  // idempotent
    EXPECT_THROW(w.write_message(ch, 0, 0, 0, "{}"), std::invalid_argument);
  }
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(file, memory);
  std::filesystem::remove(path);
}

TEST(McapWriter, WritesNothingMoreAfterAnIoError) {
  mcap::McapWriter w;
  EXPECT_THROW(w.open("/dev/full"), McapError);  // the header does not fit
  EXPECT_THROW(w.add_schema("s", "jsonschema", "{}"), McapError);
  EXPECT_NO_THROW(w.close());
  EXPECT_FALSE(w.is_open());
}

TEST(McapWriter, EmptyFileHasASummaryAndNoChunks) {
  std::vector<std::uint8_t> bytes;
  {
    mcap::McapWriter w;
    w.open_memory(&bytes);
    w.close();
  }
  const McapReader r = open_memory(bytes);
  EXPECT_TRUE(r.chunk_indexes().empty());
  ASSERT_TRUE(r.statistics());
  EXPECT_EQ(r.statistics()->message_count, 0u);
  EXPECT_EQ(r.statistics()->message_start_time, 0u);
  EXPECT_NO_THROW(r.validate());
  // magic, Header, Data End, Statistics, Summary Offset, Footer, magic.
  EXPECT_TRUE(std::equal(std::begin(mcap::kMagic), std::end(mcap::kMagic), bytes.end() - 8));
  EXPECT_EQ(r.footer().summary_start, r.data_end_offset() + 13);
}

TEST(McapWriter, RejectsUnknownChannelsAndSchemas) {
  std::vector<std::uint8_t> bytes;
  mcap::McapWriter w;
  w.open_memory(&bytes);
  EXPECT_THROW(w.add_channel(3, "/x", "json"), std::invalid_argument);
  EXPECT_THROW(w.write_message(1, 0, 0, 0, "{}"), std::invalid_argument);
  EXPECT_EQ(w.add_schema("a", "jsonschema", "{}"), 1);
  EXPECT_EQ(w.add_schema("a", "jsonschema", "{}"), 1);  // identical: same id
  EXPECT_EQ(w.add_schema("b", "jsonschema", "{}"), 2);
  mcap::WriterOptions bad;
  bad.zstd_level = 0;
  EXPECT_THROW(mcap::McapWriter{bad}, std::invalid_argument);
}

// Every single flipped byte of a file is caught by open() or validate().
TEST(McapReader, DetectsEveryFlippedByte) {
  for (const Compression c : {Compression::kNone, Compression::kZstd}) {
    const Sample s = make_sample(c, 3, 24, 500);
    ASSERT_LT(s.bytes.size(), 8000u);
    int caught_at_open = 0, caught_by_validate = 0;
    for (std::size_t i = 0; i < s.bytes.size(); ++i) {
      std::vector<std::uint8_t> bad = s.bytes;
      bad[i] ^= 0x5A;
      try {
        const McapReader r = open_memory(bad);
        r.validate();
        ADD_FAILURE() << "flipped byte " << i << " of " << s.bytes.size() << " (" << to_string(c)
                      << ") not detected";
      } catch (const McapError& e) {
        EXPECT_NE(std::string(e.what()).find("MCAP offset"), std::string::npos);
        (e.offset() < s.bytes.size() - 100 ? caught_by_validate : caught_at_open)++;
      }
    }
    EXPECT_GT(caught_by_validate, 0);
    EXPECT_GT(caught_at_open, 0);
  }
}

TEST(McapReader, ChunkCrcMismatchNamesTheChunk) {
  Sample s = make_sample(Compression::kNone, 2, 50, 700);
  const McapReader good = open_memory(s.bytes);
  const mcap::ChunkIndex ci = good.chunk_indexes().at(1);
  std::vector<std::uint8_t> bad = s.bytes;
  bad[ci.chunk_start_offset + ci.chunk_length - 5] ^= 1;  // inside a message of chunk 1
  const McapReader r = open_memory(bad);                  // the summary is intact
  try {
    r.read_chunk(ci);
    FAIL();
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), ci.chunk_start_offset);
    EXPECT_EQ(e.record(), "Chunk record");
    EXPECT_NE(std::string(e.what()).find("uncompressed_crc mismatch"), std::string::npos)
        << e.what();
  }
  // Without CRC checks the damaged chunk reads.
  mcap::ReaderOptions no_crc;
  no_crc.verify_crcs = false;
  const McapReader lax = open_memory(bad, no_crc);
  EXPECT_NO_THROW(lax.read_chunk(ci));
}

TEST(McapReader, EveryTruncationOfACompleteFileIsAClearError) {
  const Sample s = make_sample(Compression::kZstd, 2, 30, 500);
  for (std::size_t n = 0; n < s.bytes.size(); ++n) {
    const std::vector<std::uint8_t> cut(s.bytes.begin(), s.bytes.begin() + static_cast<long>(n));
    try {
      (void)open_memory(cut);
      ADD_FAILURE() << "a file cut to " << n << " bytes was accepted";
    } catch (const McapError& e) {
      EXPECT_NE(std::string(e.what()).find("MCAP offset"), std::string::npos);
    }
  }
}

TEST(McapReader, NamesAFileWithoutFooter) {
  const Sample s = make_sample(Compression::kNone, 2, 30, 500);
  const std::vector<std::uint8_t> cut(s.bytes.begin(), s.bytes.end() - 200);
  try {
    (void)open_memory(cut);
    FAIL();
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("recover()"), std::string::npos) << e.what();
  }
  std::vector<std::uint8_t> not_mcap(100, 'x');
  try {
    (void)open_memory(not_mcap);
    FAIL();
  } catch (const McapError& e) {
    EXPECT_EQ(e.offset(), 0u);
    EXPECT_NE(std::string(e.what()).find("magic"), std::string::npos);
  }
}

// ---- recovery ---------------------------------------------------------------

struct Cut {
  std::size_t chunks = 0;    // complete chunk records before the cut
  std::size_t messages = 0;  // their messages
};

TEST(McapRecover, EveryCutOfTheLastPartKeepsEveryCompleteChunk) {
  for (const Compression c : {Compression::kNone, Compression::kZstd}) {
    const Sample s = make_sample(c, 4, 60, 1000);
    const McapReader full = open_memory(s.bytes);
    const auto& chunks = full.chunk_indexes();
    ASSERT_GE(chunks.size(), 6u);
    // Messages per chunk, from the chunk-by-chunk read.
    std::vector<std::size_t> counts(chunks.size(), 0);
    full.for_each_message([&](const mcap::MessageView& m) {
      for (std::size_t k = 0; k < chunks.size(); ++k) {
        if (chunks[k].chunk_start_offset == m.chunk_offset) ++counts[k];
      }
    });
    // Cut anywhere from the start of the second-to-last chunk to the end
    // (through its message indexes, the last chunk, Data End, the summary).
    const std::size_t from = chunks[chunks.size() - 2].chunk_start_offset;
    for (std::size_t n = from; n <= s.bytes.size(); ++n) {
      const std::span<const std::uint8_t> prefix(s.bytes.data(), n);
      Cut want;
      for (std::size_t k = 0; k < chunks.size(); ++k) {
        if (chunks[k].chunk_start_offset + chunks[k].chunk_length <= n) {
          ++want.chunks;
          want.messages += counts[k];
        }
      }
      std::vector<SampleMessage> got;
      const mcap::RecoveryReport rep =
          mcap::recover(*mcap::memory_source(prefix), [&](const mcap::MessageView& m) {
            got.push_back(
                {m.channel->id, m.sequence, m.log_time, std::string(m.data.begin(), m.data.end())});
          });
      ASSERT_EQ(rep.chunks.size(), want.chunks) << "cut at " << n << ": " << rep.stop_reason;
      ASSERT_EQ(got.size(), want.messages) << "cut at " << n;
      ASSERT_TRUE(std::equal(got.begin(), got.end(), s.messages.begin())) << "cut at " << n;
      EXPECT_EQ(rep.message_count, got.size());
      EXPECT_LE(rep.valid_bytes, n);
      EXPECT_EQ(rep.channels.size(), 4u);
      if (n >= full.data_end_offset() + 13) {
        EXPECT_TRUE(rep.reached_data_end) << "cut at " << n;
      } else {
        EXPECT_FALSE(rep.reached_data_end);
        EXPECT_NE(rep.stop_reason.find("MCAP offset"), std::string::npos) << rep.stop_reason;
        EXPECT_GE(rep.stop_offset, rep.valid_bytes);
      }
    }
  }
}

TEST(McapRecover, StopsAtACorruptChunkAndKeepsTheOnesBefore) {
  const Sample s = make_sample(Compression::kZstd, 2, 200, 1000);
  const McapReader full = open_memory(s.bytes);
  const mcap::ChunkIndex& third = full.chunk_indexes().at(2);
  std::vector<std::uint8_t> bad = s.bytes;
  bad[third.chunk_start_offset + third.chunk_length - 10] ^= 0xFF;  // inside the zstd frame
  const mcap::RecoveryReport rep = mcap::recover(*mcap::memory_source(bad));
  EXPECT_EQ(rep.chunks.size(), 2u);
  EXPECT_FALSE(rep.reached_data_end);
  EXPECT_EQ(rep.stop_offset, third.chunk_start_offset);
  EXPECT_NE(rep.stop_reason.find("Chunk record"), std::string::npos) << rep.stop_reason;
}

TEST(McapRecover, ReadsHandMadeFilesAndSkipsUnknownOpcodes) {
  RawFile f;
  std::vector<std::uint8_t> records;
  auto append = [&](const std::vector<std::uint8_t>& r) {
    records.insert(records.end(), r.begin(), r.end());
  };
  append(RawFile::message(1, 10, "{\"a\":1}"));
  append(RawFile::record(0xA7, {1, 2, 3}));  // application opcode inside the chunk
  append(RawFile::message(1, 11, "{\"a\":2}"));
  f.add(RawFile::header())
      .add(RawFile::schema(1))
      .add(RawFile::channel(1, 1))
      .add(RawFile::record(0x80, {9, 9, 9, 9}))  // application opcode in the data section
      .add(RawFile::record(0x10, {}))            // reserved opcode
      .add(RawFile::message(1, 5, "{\"outside\":true}"))
      .add(RawFile::chunk(records, 10, 11))
      .data_end();
  std::vector<std::uint64_t> times;
  const mcap::RecoveryReport rep =
      mcap::recover(*mcap::memory_source(f.bytes),
                    [&](const mcap::MessageView& m) { times.push_back(m.log_time); });
  EXPECT_TRUE(rep.reached_data_end) << rep.stop_reason;
  EXPECT_EQ(times, (std::vector<std::uint64_t>{5, 10, 11}));
  EXPECT_EQ(rep.chunks.size(), 1u);
  EXPECT_EQ(rep.chunks[0].message_count, 2u);
}

struct BadCase {
  const char* name;
  RawFile file;
  const char* expect;  // in stop_reason
};

TEST(McapRecover, MalformedRecordsStopWithTheirOffsetAndName) {
  std::vector<BadCase> cases;
  auto base = [] {
    RawFile f;
    f.add(RawFile::header()).add(RawFile::schema(1)).add(RawFile::channel(1, 1));
    return f;
  };
  {
    BadCase c{"absurd length", base(), "exceeds the reader's limit"};
    c.file.add(RawFile::record(0x05, {1, 0}, std::uint64_t{1} << 62));
    cases.push_back(c);
  }
  {
    BadCase c{"length past the end", base(), "truncated: content length 5000"};
    c.file.add(RawFile::record(0x05, {1, 0, 0, 0}, 5000));
    cases.push_back(c);
  }
  {
    BadCase c{"message shorter than its fields", base(), "field log_time"};
    c.file.add(RawFile::record(0x05, {1, 0, 0, 0, 0, 0, 7}));
    cases.push_back(c);
  }
  {
    BadCase c{"string past its record", base(), "string length 1000 runs past the end"};
    std::vector<std::uint8_t> ch{2, 0, 1, 0};
    RawFile::u32(ch, 1000);
    c.file.add(RawFile::record(0x04, ch));
    cases.push_back(c);
  }
  {
    BadCase c{"message on an unknown channel", base(), "channel 9 is not defined"};
    c.file.add(RawFile::message(9, 1, "{}"));
    cases.push_back(c);
  }
  {
    BadCase c{"opcode zero", base(), "opcode 0x00 is not valid"};
    c.file.add(RawFile::record(0x00, {}));
    cases.push_back(c);
  }
  {
    BadCase c{"chunk CRC", base(), "uncompressed_crc mismatch"};
    c.file.add(RawFile::chunk(RawFile::message(1, 3, "{}"), 3, 3, 0x12345678u));
    cases.push_back(c);
  }
  {
    BadCase c{"chunk size mismatch", base(), "differs from uncompressed_size"};
    std::vector<std::uint8_t> chunk = RawFile::chunk(RawFile::message(1, 3, "{}"), 3, 3);
    chunk[1 + 8 + 16] += 1;  // uncompressed_size
    c.file.add(chunk);
    cases.push_back(c);
  }
  {
    BadCase c{"record inside a chunk runs past it", base(), "runs past the end of the chunk"};
    std::vector<std::uint8_t> inner = RawFile::record(0x05, {1, 0}, 900);
    c.file.add(RawFile::chunk(inner, 0, 0));
    cases.push_back(c);
  }
  {
    BadCase c{"message time outside its chunk", base(), "outside the chunk's"};
    c.file.add(RawFile::chunk(RawFile::message(1, 50, "{}"), 3, 4));
    cases.push_back(c);
  }
  {
    BadCase c{"unknown compression", base(), "compression \"lz4\" is not supported"};
    std::vector<std::uint8_t> content;
    RawFile::u64(content, 0);
    RawFile::u64(content, 0);
    RawFile::u64(content, 4);
    RawFile::u32(content, 0);
    RawFile::str(content, "lz4");
    RawFile::u64(content, 4);
    content.insert(content.end(), {1, 2, 3, 4});
    c.file.add(RawFile::record(0x06, content));
    cases.push_back(c);
  }
  {
    BadCase c{"message index not a multiple of 16", base(), "not a multiple of 16"};
    std::vector<std::uint8_t> mi{1, 0};
    RawFile::u32(mi, 3);
    mi.insert(mi.end(), {1, 2, 3});
    c.file.add(RawFile::record(0x07, mi));
    cases.push_back(c);
  }
  {
    BadCase c{"summary record in the data section", base(), "may not appear in the data section"};
    c.file.add(RawFile::record(0x0B, std::vector<std::uint8_t>(46, 0)));
    cases.push_back(c);
  }
  {
    BadCase c{"data CRC", base(), "data_section_crc mismatch"};
    c.file.add(RawFile::record(0x0F, {1, 2, 3, 4}));
    cases.push_back(c);
  }
  {
    BadCase c{"channel before its schema", RawFile{}, "names schema 4, not defined before it"};
    c.file.add(RawFile::header()).add(RawFile::channel(1, 4));
    cases.push_back(c);
  }
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const mcap::RecoveryReport rep = mcap::recover(*mcap::memory_source(c.file.bytes));
    EXPECT_FALSE(rep.reached_data_end);
    EXPECT_NE(rep.stop_reason.find(c.expect), std::string::npos) << rep.stop_reason;
    EXPECT_NE(rep.stop_reason.find("MCAP offset " + std::to_string(rep.stop_offset)),
              std::string::npos)
        << rep.stop_reason;
    EXPECT_EQ(rep.message_count, 0u);
  }
}

TEST(McapRecover, AbsurdLengthInAFileAllocatesNothingLarge) {
  RawFile f;
  f.add(RawFile::header()).add(RawFile::record(0x06, {0, 0}, ~0ull - 100));
  const auto path = std::filesystem::path(::testing::TempDir()) / "absurd.mcap";
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(f.bytes.data()), static_cast<long>(f.bytes.size()));
  mcap::ReaderOptions unlimited;
  unlimited.max_record_bytes = ~0ull;
  const mcap::RecoveryReport rep = mcap::recover(path, {}, unlimited);
  EXPECT_NE(rep.stop_reason.find("truncated"), std::string::npos) << rep.stop_reason;
  EXPECT_NE(rep.stop_reason.find("Chunk record"), std::string::npos) << rep.stop_reason;
  std::filesystem::remove(path);
}

TEST(McapRecover, ThrowsOnlyWithoutMagicOrHeader) {
  EXPECT_THROW(mcap::recover(*mcap::memory_source({})), McapError);
  RawFile f;
  f.add(RawFile::schema(1));
  EXPECT_THROW(mcap::recover(*mcap::memory_source(f.bytes)), McapError);
  RawFile g;
  g.add(RawFile::header());
  const mcap::RecoveryReport rep = mcap::recover(*mcap::memory_source(g.bytes));
  EXPECT_NE(rep.stop_reason.find("without Data End"), std::string::npos) << rep.stop_reason;
}

TEST(McapReader, SummaryProblemsAreNamed) {
  // A summary offset that points at the wrong place.
  Sample s = make_sample(Compression::kNone, 2, 20, 500);
  const McapReader good = open_memory(s.bytes);
  const mcap::SummaryOffset so = good.summary_offsets().at(0);
  std::vector<std::uint8_t> bad = s.bytes;
  // The first Summary Offset record's group_start, its CRC made right again.
  const std::size_t at = good.footer().summary_offset_start + 9 + 1;
  bad[at] += 1;
  {
    // Recompute the summary CRC so that only the offset is wrong.
    const std::size_t footer_at = bad.size() - 8 - 29;
    const std::uint32_t crc = mcap::crc32(0, bad.data() + good.footer().summary_start,
                                          footer_at + 25 - good.footer().summary_start);
    for (int i = 0; i < 4; ++i) bad[footer_at + 25 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  }
  try {
    (void)open_memory(bad);
    FAIL();
  } catch (const McapError& e) {
    EXPECT_EQ(e.record(), "Summary Offset record");
    EXPECT_NE(std::string(e.what()).find("does not match the summary"), std::string::npos)
        << e.what();
  }
  (void)so;
}

// The checked-in seeds of mcap_reader_fuzz are what their names say.
TEST(McapFuzzSeeds, AreWhatTheirNamesSay) {
  const std::filesystem::path dir =
      std::filesystem::path(CRANED_SOURCE_DIR) / "tests/fuzz/mcap_reader_corpus";
  int seen = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    SCOPED_TRACE(name);
    std::ifstream in(e.path(), std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
    ASSERT_LT(bytes.size(), 20000u);
    bool whole = false;
    try {
      McapReader::open(mcap::memory_source(bytes)).validate();
      whole = true;
    } catch (const McapError&) {
    }
    // attachment_*: whole MCAP files whose compressed attachment decodes
    // (attachment_zstd) or not (its corrupt and wrong-size variants).
    const bool attachment = name.rfind("attachment_", 0) == 0;
    EXPECT_EQ(whole, name.rfind("valid_", 0) == 0 || attachment);
    if (attachment) {
      bool decodes = false;
      try {
        (void)craned::record::read_attachments(McapReader::open(mcap::memory_source(bytes)));
        decodes = true;
      } catch (const McapError&) {
      }
      EXPECT_EQ(decodes, name == "attachment_zstd");
    }
    const mcap::RecoveryReport rep = mcap::recover(*mcap::memory_source(bytes));
    // A broken summary leaves the data section whole.
    const bool data_whole =
        name.rfind("valid_", 0) == 0 || attachment || name == "crc_broken_summary";
    EXPECT_EQ(rep.reached_data_end, data_whole) << rep.stop_reason;
    ++seen;
  }
  EXPECT_GE(seen, 10);
}

}  // namespace
}  // namespace craned::record
