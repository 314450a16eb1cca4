// MCAP record encoding/decoding shared by the writer, the reader and
// recover(): CRC32, the field parsers, chunk decompression.
#include <zstd.h>

#include <array>
#include <cstdio>
#include <memory>
#include <utility>

#include "bytes.hpp"

namespace craned::record::mcap {

namespace {

// CRC32, reflected polynomial 0xEDB88320, sliced by 8 bytes.
struct CrcTables {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  constexpr CrcTables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t r = i;
      for (int k = 0; k < 8; ++k) r = (r & 1u) != 0 ? (r >> 1) ^ 0xEDB88320u : r >> 1;
      t[0][i] = r;
    }
    for (std::size_t s = 1; s < 8; ++s) {
      for (std::size_t i = 0; i < 256; ++i)
        t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFFu];
    }
  }
};
constexpr CrcTables kCrc{};

}  // namespace

std::uint32_t crc32(std::uint32_t crc, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::uint32_t r = ~crc;
  while (size >= 8) {
    const std::uint32_t lo = r ^ detail::get_u32(p);
    const std::uint32_t hi = detail::get_u32(p + 4);
    r = kCrc.t[7][lo & 0xFFu] ^ kCrc.t[6][(lo >> 8) & 0xFFu] ^ kCrc.t[5][(lo >> 16) & 0xFFu] ^
        kCrc.t[4][lo >> 24] ^ kCrc.t[3][hi & 0xFFu] ^ kCrc.t[2][(hi >> 8) & 0xFFu] ^
        kCrc.t[1][(hi >> 16) & 0xFFu] ^ kCrc.t[0][hi >> 24];
    p += 8;
    size -= 8;
  }
  while (size-- > 0) r = kCrc.t[0][(r ^ *p++) & 0xFFu] ^ (r >> 8);
  return ~r;
}

std::string opcode_name(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader:
      return "Header";
    case Opcode::kFooter:
      return "Footer";
    case Opcode::kSchema:
      return "Schema";
    case Opcode::kChannel:
      return "Channel";
    case Opcode::kMessage:
      return "Message";
    case Opcode::kChunk:
      return "Chunk";
    case Opcode::kMessageIndex:
      return "Message Index";
    case Opcode::kChunkIndex:
      return "Chunk Index";
    case Opcode::kAttachment:
      return "Attachment";
    case Opcode::kAttachmentIndex:
      return "Attachment Index";
    case Opcode::kStatistics:
      return "Statistics";
    case Opcode::kMetadata:
      return "Metadata";
    case Opcode::kMetadataIndex:
      return "Metadata Index";
    case Opcode::kSummaryOffset:
      return "Summary Offset";
    case Opcode::kDataEnd:
      return "Data End";
  }
  char buf[24];
  std::snprintf(buf, sizeof buf, "opcode 0x%02X", static_cast<unsigned>(opcode));
  return buf;
}

namespace {
std::string error_text(std::uint64_t offset, const std::string& record, const std::string& m) {
  std::string s = "MCAP offset " + std::to_string(offset);
  if (!record.empty()) s += " (" + record + ")";
  return s + ": " + m;
}
}  // namespace

McapError::McapError(std::uint64_t offset, std::string record, const std::string& message)
    : std::runtime_error(error_text(offset, record, message)),
      offset_(offset),
      record_(std::move(record)),
      detail_(message) {}

const char* to_string(Compression c) {
  return c == Compression::kZstd ? "zstd" : "";
}

namespace detail {

const std::string& record_name(std::uint8_t opcode) {
  static const std::array<std::string, 256> names = [] {
    std::array<std::string, 256> n;
    for (int op = 0; op < 256; ++op) n[op] = opcode_name(static_cast<std::uint8_t>(op)) + " record";
    return n;
  }();
  return names[opcode];
}

void put_string_map(std::vector<std::uint8_t>& out, const KeyValueMap& map) {
  const std::size_t at = out.size();
  put_u32(out, 0);
  for (const auto& [k, v] : map) {
    put_string(out, k);
    put_string(out, v);
  }
  const auto n = static_cast<std::uint32_t>(out.size() - at - 4);
  for (int i = 0; i < 4; ++i) out[at + i] = static_cast<std::uint8_t>(n >> (8 * i));
}

void put_u16_u64_map(std::vector<std::uint8_t>& out,
                     const std::map<std::uint16_t, std::uint64_t>& map) {
  put_u32(out, static_cast<std::uint32_t>(map.size() * 10));
  for (const auto& [k, v] : map) {
    put_u16(out, k);
    put_u64(out, v);
  }
}

KeyValueMap Cursor::string_map(const char* field) {
  const std::span<const std::uint8_t> bytes = bytes32(field);
  Cursor inner(bytes, offset() - bytes.size(), record_, record_offset_);
  KeyValueMap map;
  while (inner.remaining() > 0) {
    std::string key = inner.string(field);
    std::string value = inner.string(field);
    if (!map.emplace(std::move(key), std::move(value)).second) {
      inner.fail(std::string("field ") + field + ": duplicate key");
    }
  }
  return map;
}

std::map<std::uint16_t, std::uint64_t> Cursor::u16_u64_map(const char* field) {
  const std::span<const std::uint8_t> bytes = bytes32(field);
  Cursor inner(bytes, offset() - bytes.size(), record_, record_offset_);
  if (bytes.size() % 10 != 0) {
    inner.fail(std::string("field ") + field + ": length " + std::to_string(bytes.size()) +
               " is not a multiple of 10 (uint16 key + uint64 value)");
  }
  std::map<std::uint16_t, std::uint64_t> map;
  while (inner.remaining() > 0) {
    const std::uint16_t key = inner.u16(field);
    const std::uint64_t value = inner.u64(field);
    if (!map.emplace(key, value).second) {
      inner.fail(std::string("field ") + field + ": duplicate key " + std::to_string(key));
    }
  }
  return map;
}

Header parse_header(Cursor& c) {
  Header h;
  h.profile = c.string("profile");
  h.library = c.string("library");
  return h;
}

Schema parse_schema(Cursor& c) {
  Schema s;
  s.id = c.u16("id");
  s.name = c.string("name");
  s.encoding = c.string("encoding");
  const auto data = c.bytes32("data");
  s.data.assign(reinterpret_cast<const char*>(data.data()), data.size());
  return s;
}

Channel parse_channel(Cursor& c) {
  Channel ch;
  ch.id = c.u16("id");
  ch.schema_id = c.u16("schema_id");
  ch.topic = c.string("topic");
  ch.message_encoding = c.string("message_encoding");
  ch.metadata = c.string_map("metadata");
  return ch;
}

MessageRecord parse_message(Cursor& c) {
  MessageRecord m;
  m.channel_id = c.u16("channel_id");
  m.sequence = c.u32("sequence");
  m.log_time = c.u64("log_time");
  m.publish_time = c.u64("publish_time");
  m.data = c.rest();
  return m;
}

ChunkRecord parse_chunk(Cursor& c) {
  ChunkRecord ch;
  ch.message_start_time = c.u64("message_start_time");
  ch.message_end_time = c.u64("message_end_time");
  ch.uncompressed_size = c.u64("uncompressed_size");
  ch.uncompressed_crc = c.u32("uncompressed_crc");
  ch.compression = c.string("compression");
  ch.records = c.bytes64("records");
  if (ch.message_start_time > ch.message_end_time) {
    c.fail("message_start_time " + std::to_string(ch.message_start_time) +
           " is after message_end_time " + std::to_string(ch.message_end_time));
  }
  return ch;
}

MessageIndexRecord parse_message_index(Cursor& c) {
  MessageIndexRecord mi;
  mi.channel_id = c.u16("channel_id");
  const auto bytes = c.bytes32("records");
  if (bytes.size() % 16 != 0) {
    c.fail("field records: length " + std::to_string(bytes.size()) +
           " is not a multiple of 16 (timestamp + offset)");
  }
  mi.entries.reserve(bytes.size() / 16);
  for (std::size_t i = 0; i < bytes.size(); i += 16) {
    mi.entries.emplace_back(get_u64(bytes.data() + i), get_u64(bytes.data() + i + 8));
  }
  return mi;
}

ChunkIndex parse_chunk_index(Cursor& c) {
  ChunkIndex ci;
  ci.message_start_time = c.u64("message_start_time");
  ci.message_end_time = c.u64("message_end_time");
  ci.chunk_start_offset = c.u64("chunk_start_offset");
  ci.chunk_length = c.u64("chunk_length");
  ci.message_index_offsets = c.u16_u64_map("message_index_offsets");
  ci.message_index_length = c.u64("message_index_length");
  ci.compression = c.string("compression");
  ci.compressed_size = c.u64("compressed_size");
  ci.uncompressed_size = c.u64("uncompressed_size");
  return ci;
}

Attachment parse_attachment(Cursor& c, bool verify) {
  const std::size_t start = c.position();
  Attachment a;
  a.log_time = c.u64("log_time");
  a.create_time = c.u64("create_time");
  a.name = c.string("name");
  a.media_type = c.string("media_type");
  const auto data = c.bytes64("data");
  a.data.assign(data.begin(), data.end());
  const std::span<const std::uint8_t> fields = c.consumed_since(start);
  a.crc = c.u32("crc");
  if (verify && a.crc != 0) {
    const std::uint32_t crc = crc32(fields);
    if (crc != a.crc) {
      char m[96];
      std::snprintf(m, sizeof m, "field crc: the fields have CRC 0x%08X, stored 0x%08X", crc,
                    a.crc);
      c.fail(m);
    }
  }
  return a;
}

AttachmentIndex parse_attachment_index(Cursor& c) {
  AttachmentIndex ai;
  ai.offset = c.u64("offset");
  ai.length = c.u64("length");
  ai.log_time = c.u64("log_time");
  ai.create_time = c.u64("create_time");
  ai.data_size = c.u64("data_size");
  ai.name = c.string("name");
  ai.media_type = c.string("media_type");
  return ai;
}

Statistics parse_statistics(Cursor& c) {
  Statistics s;
  s.message_count = c.u64("message_count");
  s.schema_count = c.u16("schema_count");
  s.channel_count = c.u32("channel_count");
  s.attachment_count = c.u32("attachment_count");
  s.metadata_count = c.u32("metadata_count");
  s.chunk_count = c.u32("chunk_count");
  s.message_start_time = c.u64("message_start_time");
  s.message_end_time = c.u64("message_end_time");
  s.channel_message_counts = c.u16_u64_map("channel_message_counts");
  return s;
}

Metadata parse_metadata(Cursor& c) {
  Metadata m;
  m.name = c.string("name");
  m.metadata = c.string_map("metadata");
  return m;
}

MetadataIndex parse_metadata_index(Cursor& c) {
  MetadataIndex mi;
  mi.offset = c.u64("offset");
  mi.length = c.u64("length");
  mi.name = c.string("name");
  return mi;
}

SummaryOffset parse_summary_offset(Cursor& c) {
  SummaryOffset so;
  so.group_opcode = c.u8("group_opcode");
  so.group_start = c.u64("group_start");
  so.group_length = c.u64("group_length");
  return so;
}

Footer parse_footer(Cursor& c) {
  Footer f;
  f.summary_start = c.u64("summary_start");
  f.summary_offset_start = c.u64("summary_offset_start");
  f.summary_crc = c.u32("summary_crc");
  return f;
}

std::uint32_t parse_data_end(Cursor& c) {
  return c.u32("data_section_crc");
}

void decode_chunk_records(const ChunkRecord& chunk, std::uint64_t offset,
                          const ReaderOptions& options, std::vector<std::uint8_t>& out) {
  const std::string where = "Chunk record";
  if (chunk.uncompressed_size > options.max_chunk_uncompressed_bytes) {
    throw McapError(offset, where,
                    "uncompressed_size " + std::to_string(chunk.uncompressed_size) +
                        " exceeds the reader's limit of " +
                        std::to_string(options.max_chunk_uncompressed_bytes) + " bytes");
  }
  const auto size = static_cast<std::size_t>(chunk.uncompressed_size);
  if (chunk.compression.empty()) {
    if (chunk.records.size() != size) {
      throw McapError(offset, where,
                      "uncompressed chunk: records length " + std::to_string(chunk.records.size()) +
                          " differs from uncompressed_size " + std::to_string(size));
    }
    out.assign(chunk.records.begin(), chunk.records.end());
  } else if (chunk.compression == "zstd") {
    const unsigned long long content =
        ZSTD_getFrameContentSize(chunk.records.data(), chunk.records.size());
    if (content == ZSTD_CONTENTSIZE_ERROR) {
      throw McapError(offset, where, "zstd: the records are not a zstd frame");
    }
    if (content != ZSTD_CONTENTSIZE_UNKNOWN && content != size) {
      throw McapError(offset, where,
                      "zstd frame holds " + std::to_string(content) +
                          " bytes, uncompressed_size says " + std::to_string(size));
    }
    // One decompression context per thread, reused (creating one costs more
    // than decompressing a small chunk).
    struct DctxFree {
      void operator()(ZSTD_DCtx* d) const { ZSTD_freeDCtx(d); }
    };
    thread_local std::unique_ptr<ZSTD_DCtx, DctxFree> dctx(ZSTD_createDCtx());
    if (!dctx) throw McapError(offset, where, "zstd: no memory for a decompression context");
    out.resize(size);
    const std::size_t n = ZSTD_decompressDCtx(dctx.get(), out.data(), out.size(),
                                              chunk.records.data(), chunk.records.size());
    if (ZSTD_isError(n) != 0u) {
      throw McapError(offset, where, std::string("zstd: ") + ZSTD_getErrorName(n));
    }
    if (n != size) {
      throw McapError(offset, where,
                      "zstd: decompressed " + std::to_string(n) +
                          " bytes, uncompressed_size says " + std::to_string(size));
    }
  } else {
    throw McapError(
        offset, where,
        "compression \"" + chunk.compression + "\" is not supported (\"\" or \"zstd\")");
  }
  if (options.verify_crcs && chunk.uncompressed_crc != 0) {
    const std::uint32_t crc = crc32(out);
    if (crc != chunk.uncompressed_crc) {
      char m[96];
      std::snprintf(m, sizeof m,
                    "uncompressed_crc mismatch: records have CRC 0x%08X, stored 0x%08X", crc,
                    chunk.uncompressed_crc);
      throw McapError(offset, where, m);
    }
  }
}

void walk_chunk(std::span<const std::uint8_t> records, std::uint64_t chunk_offset,
                const ChunkVisitor& visit) {
  std::size_t pos = 0;
  // Every error names the chunk (its file offset) and the offset of the
  // record inside its uncompressed records.
  auto fail = [&](const std::string& record, const std::string& m) {
    throw McapError(chunk_offset, "Chunk record",
                    "uncompressed offset " + std::to_string(pos) + " (" + record + "): " + m);
  };
  while (pos < records.size()) {
    if (records.size() - pos < 9) {
      fail("record", std::to_string(records.size() - pos) +
                         " bytes left in the chunk, too few for a record's opcode and length");
    }
    const std::uint8_t op = records[pos];
    const std::uint64_t len = get_u64(records.data() + pos + 1);
    const std::string& name = record_name(op);
    if (len > records.size() - pos - 9) {
      fail(name, "content length " + std::to_string(len) + " runs past the end of the chunk (" +
                     std::to_string(records.size() - pos - 9) + " bytes left)");
    }
    try {
      Cursor c(records.subspan(pos + 9, static_cast<std::size_t>(len)), pos + 9, name, pos);
      switch (op) {
        case static_cast<std::uint8_t>(Opcode::kSchema): {
          const Schema s = parse_schema(c);
          if (visit.schema) visit.schema(s);
          break;
        }
        case static_cast<std::uint8_t>(Opcode::kChannel): {
          const Channel ch = parse_channel(c);
          if (visit.channel) visit.channel(ch);
          break;
        }
        case static_cast<std::uint8_t>(Opcode::kMessage): {
          const MessageRecord m = parse_message(c);
          if (visit.message) visit.message(m, pos);
          break;
        }
        case 0x00:
          c.fail("opcode 0x00 is not valid");
        default:
          if (op <= static_cast<std::uint8_t>(Opcode::kDataEnd)) {
            c.fail("this record may not appear inside a chunk");
          }
          break;  // unknown opcode: skipped, as the spec asks
      }
    } catch (const McapError& e) {
      if (e.record() == "Chunk record") throw;
      fail(e.record(), e.detail());
    }
    pos += 9 + static_cast<std::size_t>(len);
  }
}

}  // namespace detail
}  // namespace craned::record::mcap
