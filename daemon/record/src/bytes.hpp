// Little-endian encoding and bounds-checked decoding of MCAP fields (private
// to craned_mcap). Every decoding error is an McapError naming the absolute
// offset, the record and the field.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "craned/record/mcap.hpp"

namespace craned::record::mcap::detail {

// ---- encoding --------------------------------------------------------------

inline void put_u8(std::vector<std::uint8_t>& out, std::uint8_t v) {
  out.push_back(v);
}
inline void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
inline void put_bytes(std::vector<std::uint8_t>& out, const void* data, std::size_t n) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  out.insert(out.end(), p, p + n);
}
/// Overwrites 8 bytes at `at` (a length patched after the content is known).
inline void patch_u64(std::vector<std::uint8_t>& out, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void put_string(std::vector<std::uint8_t>& out, std::string_view s) {
  put_u32(out, static_cast<std::uint32_t>(s.size()));
  put_bytes(out, s.data(), s.size());
}
void put_string_map(std::vector<std::uint8_t>& out, const KeyValueMap& map);
void put_u16_u64_map(std::vector<std::uint8_t>& out,
                     const std::map<std::uint16_t, std::uint64_t>& map);

inline std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline std::uint64_t get_u64(const std::uint8_t* p) {
  return static_cast<std::uint64_t>(get_u32(p)) |
         (static_cast<std::uint64_t>(get_u32(p + 4)) << 32);
}

// ---- decoding --------------------------------------------------------------

/// "Chunk record", "opcode 0x42 record", ...: one string per opcode, made once.
const std::string& record_name(std::uint8_t opcode);

/// Reads the content of one record. `base` is the absolute offset of
/// bytes[0] (for messages), `record` its name ("Chunk record", "Message
/// record in chunk at 1234").
class Cursor {
 public:
  /// `base`: offset of bytes[0]; `record_offset`: of the record's opcode
  /// (what errors name).
  /// `record` must outlive the cursor (record_name() gives such names).
  Cursor(std::span<const std::uint8_t> bytes, std::uint64_t base, std::string_view record,
         std::uint64_t record_offset)
      : bytes_(bytes), base_(base), record_(record), record_offset_(record_offset) {}

  std::uint8_t u8(const char* field) { return *take(1, field); }
  std::uint16_t u16(const char* field) { return get_u16(take(2, field)); }
  std::uint32_t u32(const char* field) { return get_u32(take(4, field)); }
  std::uint64_t u64(const char* field) { return get_u64(take(8, field)); }
  std::string string(const char* field) {
    const std::uint32_t n = u32(field);
    const std::uint8_t* p = take(n, field, "string length");
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  /// uint32 length-prefixed bytes.
  std::span<const std::uint8_t> bytes32(const char* field) {
    const std::uint32_t n = u32(field);
    return {take(n, field, "length"), n};
  }
  /// uint64 length-prefixed bytes.
  std::span<const std::uint8_t> bytes64(const char* field) {
    const std::uint64_t n = u64(field);
    return {take(n, field, "length"), static_cast<std::size_t>(n)};
  }
  /// Everything left (Message data).
  std::span<const std::uint8_t> rest() {
    auto r = bytes_.subspan(pos_);
    pos_ = bytes_.size();
    return r;
  }
  KeyValueMap string_map(const char* field);
  std::map<std::uint16_t, std::uint64_t> u16_u64_map(const char* field);

  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t position() const { return pos_; }
  /// The bytes read since position() was `start`.
  std::span<const std::uint8_t> consumed_since(std::size_t start) const {
    return bytes_.subspan(start, pos_ - start);
  }
  std::uint64_t offset() const { return base_ + pos_; }
  std::string_view record() const { return record_; }
  [[noreturn]] void fail(const std::string& message) const {
    throw McapError(record_offset_, std::string(record_), message);
  }

 private:
  const std::uint8_t* take(std::uint64_t n, const char* field, const char* what = nullptr) {
    if (n > remaining()) {
      std::string m = std::string("field ") + field + " (at " + std::to_string(offset()) + "): ";
      if (what != nullptr) {
        m += std::string(what) + " " + std::to_string(n) + " runs past the end of the record (" +
             std::to_string(remaining()) + " bytes left)";
      } else {
        m += "the record ends (" + std::to_string(remaining()) + " bytes left, " +
             std::to_string(n) + " needed)";
      }
      fail(m);
    }
    const std::uint8_t* p = bytes_.data() + pos_;
    pos_ += static_cast<std::size_t>(n);
    return p;
  }

  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
  std::uint64_t base_;
  std::string_view record_;
  std::uint64_t record_offset_;
};

/// One record framed in a byte range: opcode, content, and where it lies.
struct RecordFrame {
  std::uint8_t opcode = 0;
  std::uint64_t offset = 0;  ///< of the opcode byte
  std::uint64_t content_length = 0;
  std::span<const std::uint8_t> content;
  std::uint64_t total_length() const { return 1 + 8 + content_length; }
};

// Record parsers (content only). `where` is the record's name for errors.
Header parse_header(Cursor& c);
Schema parse_schema(Cursor& c);
Channel parse_channel(Cursor& c);
struct MessageRecord {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::span<const std::uint8_t> data;
};
MessageRecord parse_message(Cursor& c);
struct ChunkRecord {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  std::span<const std::uint8_t> records;
};
ChunkRecord parse_chunk(Cursor& c);
struct MessageIndexRecord {
  std::uint16_t channel_id = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> entries;
};
MessageIndexRecord parse_message_index(Cursor& c);
ChunkIndex parse_chunk_index(Cursor& c);
/// Parses an Attachment and checks its CRC (when verify and not 0).
/// `content_offset` is the absolute offset of the content.
Attachment parse_attachment(Cursor& c, bool verify);
AttachmentIndex parse_attachment_index(Cursor& c);
Statistics parse_statistics(Cursor& c);
Metadata parse_metadata(Cursor& c);
MetadataIndex parse_metadata_index(Cursor& c);
SummaryOffset parse_summary_offset(Cursor& c);
Footer parse_footer(Cursor& c);
std::uint32_t parse_data_end(Cursor& c);

/// Decompresses (or copies) a chunk's records into `out`, checking the size
/// and the CRC. `offset` is the chunk record's offset (for errors).
void decode_chunk_records(const ChunkRecord& chunk, std::uint64_t offset,
                          const ReaderOptions& options, std::vector<std::uint8_t>& out);

/// Walks the Message records of decoded chunk `records` (Schema and Channel
/// records are passed to the callbacks too; unknown opcodes skipped; any
/// other record is an error). Throws McapError naming the chunk's offset and
/// the record's offset in the uncompressed records; an McapError thrown by a
/// callback is named the same way.
struct ChunkVisitor {
  std::function<void(const Schema&)> schema;
  std::function<void(const Channel&)> channel;
  /// offset: of the Message record inside the uncompressed records.
  std::function<void(const MessageRecord&, std::uint64_t offset)> message;
};
void walk_chunk(std::span<const std::uint8_t> records, std::uint64_t chunk_offset,
                const ChunkVisitor& visit);

}  // namespace craned::record::mcap::detail
