// craned's MCAP writer and reader (https://mcap.dev/spec, major version 0).
// No C++ MCAP library is packaged in Debian; this is the small subset craned
// needs, written to the public specification and checked against the
// reference TypeScript reader (@mcap/core, tools/mcap-check).
//
// Threads: none of this is real-time. McapWriter is used by the recorder
// thread (recorder.hpp) and by tools; McapReader and recover() by tools and
// tests. Each object belongs to one thread at a time.
//
// The file McapWriter writes (all integers little-endian; a record is
// opcode u8, content length u64, content):
//
//   magic         0x89 'M' 'C' 'A' 'P' '0' '\r' '\n'
//   Header        profile (""), library ("craned <version>")
//   Schema        written to the data section when it is added
//   Channel       written to the data section when it is added
//   Metadata      written when added (the recorder: "craned.recording" with
//                 the wall-clock time the file was opened)
//   Attachment    written when added, with the CRC32 of its fields
//   Chunk         message_start/end_time, uncompressed size, CRC32 of the
//                 uncompressed records, compression "" or "zstd", records:
//                 the Message records of the chunk (never Schema/Channel,
//                 which precede every chunk that uses them)
//   Message Index one per channel that has messages in the chunk, right after
//                 the chunk, channels in ascending id, entries (log_time,
//                 offset into the uncompressed records) sorted by log time
//   ...           more chunks, metadata, attachments
//   Data End      CRC32 of every byte from the leading magic up to Data End
//   -- summary section, records grouped by opcode in this order:
//   Schema*, Channel*, Statistics, Metadata Index*, Attachment Index*,
//   Chunk Index*
//   Summary Offset*  one per non-empty group above
//   Footer        summary_start, summary_offset_start, summary CRC32 (every
//                 byte from summary_start through the footer's
//                 summary_offset_start field)
//   magic
//
// A chunk is written once it holds chunk_size_bytes of records or when the
// caller flushes it (the recorder flushes on a timer too), so a file cut short
// by a crash or power loss loses at most the open chunk: recover() scans the
// data section record by record and returns every complete chunk.
//
// CRC32 is the one of zlib and the spec (reflected polynomial 0xEDB88320,
// initial value and final xor 0xFFFFFFFF).
//
// Bad input never crashes the reader and never makes it allocate more than
// the file holds (or ReaderOptions allows): every error is an McapError
// naming the byte offset, the record and the field, e.g.
//   "MCAP offset 4242 (Chunk record): field records: length 99999 runs past
//    the end of the record (12 bytes left)".
// Unknown opcodes (0x10-0xFF) are skipped, as the spec asks; opcode 0x00 is
// an error. Fields appended to a known record by a later spec version are
// ignored (except in Message and Footer, which cannot grow).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace craned::record::mcap {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// "Chunk", "Message Index", ...; "opcode 0x42" for others.
std::string opcode_name(std::uint8_t opcode);

/// CRC32 (zlib/MCAP). Chains like zlib's crc32(): crc32(crc32(0, a), b) ==
/// crc32(0, a + b).
std::uint32_t crc32(std::uint32_t crc, const void* data, std::size_t size);
inline std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  return crc32(0, bytes.data(), bytes.size());
}

/// Every format or I/O error of the reader and writer.
class McapError : public std::runtime_error {
 public:
  McapError(std::uint64_t offset, std::string record, const std::string& message);
  /// Byte offset in the file of the record (for a record inside a chunk: of
  /// the chunk, and the message names the offset in its uncompressed records).
  std::uint64_t offset() const { return offset_; }
  /// The record being read or written, e.g. "Chunk record"; "" for the file.
  const std::string& record() const { return record_; }
  /// what() without the "MCAP offset N (record): " prefix.
  const std::string& detail() const { return detail_; }

 private:
  std::uint64_t offset_;
  std::string record_;
  std::string detail_;
};

using KeyValueMap = std::map<std::string, std::string>;

// ---- records ---------------------------------------------------------------

struct Header {
  std::string profile;
  std::string library;
};

struct Schema {
  std::uint16_t id = 0;
  std::string name;
  std::string encoding;  ///< "jsonschema"
  std::string data;      ///< the JSON Schema text
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  ///< 0: no schema
  std::string topic;
  std::string message_encoding;  ///< "json"
  KeyValueMap metadata;
};

/// A message as read: data points into the reader's buffer and is valid only
/// during the callback that receives it.
struct MessageView {
  const Channel* channel = nullptr;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;      ///< ns
  std::uint64_t publish_time = 0;  ///< ns
  std::span<const std::uint8_t> data;
  std::uint64_t chunk_offset = 0;  ///< file offset of the chunk holding it (0: none)
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  ///< whole record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct Attachment {
  std::uint64_t log_time = 0;
  std::uint64_t create_time = 0;
  std::string name;
  std::string media_type;
  std::vector<std::uint8_t> data;
  std::uint32_t crc = 0;
};

struct AttachmentIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::uint64_t log_time = 0;
  std::uint64_t create_time = 0;
  std::uint64_t data_size = 0;
  std::string name;
  std::string media_type;
};

struct Metadata {
  std::string name;
  KeyValueMap metadata;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

struct Footer {
  std::uint64_t summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};

// ---- writer ----------------------------------------------------------------

enum class Compression { kNone, kZstd };
const char* to_string(Compression c);  ///< "" or "zstd", as in the Chunk record

struct WriterOptions {
  std::string profile;  ///< "" (no well-known profile for JSON)
  std::string library;  ///< "" -> "craned <version>"
  Compression compression = Compression::kZstd;
  int zstd_level = 3;  ///< 1 (fast) .. 19
  /// A chunk is written once its uncompressed records reach this size.
  std::uint64_t chunk_size_bytes = 1u << 20;
  /// fdatasync() after every chunk, metadata and attachment, and at close:
  /// what was written survives a power loss.
  bool sync_each_chunk = false;
};

/// Writes one MCAP file. Not thread-safe. Every method throws McapError on an
/// I/O error; the writer then writes nothing more (later calls throw
/// McapError, close() closes the file as it is, which recover() reads).
/// std::invalid_argument on a programming error (unknown channel id, a record
/// after close()).
class McapWriter {
 public:
  explicit McapWriter(WriterOptions options = {});
  ~McapWriter();  ///< closes an open file (errors are swallowed: call close())
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// Creates `path` (truncating it, or failing if it exists when `exclusive`)
  /// and writes the magic and the Header.
  void open(const std::filesystem::path& path, bool exclusive = false);
  /// Writes into `out` instead of a file (tests, fuzz seeds).
  void open_memory(std::vector<std::uint8_t>* out);
  bool is_open() const;

  /// Returns the schema id (1, 2, ...); an identical schema returns its id.
  std::uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  /// Returns the channel id (1, 2, ...). schema_id 0 or one add_schema gave.
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding, const KeyValueMap& metadata = {});
  /// Appends a Message record to the open chunk (writing the chunk when it is
  /// full). `sequence` is the publisher's counter (gaps show lost messages).
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, std::span<const std::uint8_t> data);
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, std::string_view data);
  void write_metadata(std::string_view name, const KeyValueMap& metadata);
  void write_attachment(std::string_view name, std::string_view media_type, std::uint64_t log_time,
                        std::uint64_t create_time, std::span<const std::uint8_t> data);
  /// Writes the open chunk (if it holds a message) and its message indexes.
  void flush_chunk();
  /// flush_chunk(), Data End, the summary, the summary offsets, the Footer and
  /// the closing magic; then closes the file. Idempotent.
  void close();
  /// Closes the file as it is, writing nothing more (after an I/O error: what
  /// was written stays readable by recover()).
  void abandon() noexcept;

  /// Bytes written to the file so far (the open chunk not included).
  std::uint64_t file_bytes() const { return position_; }
  /// Uncompressed bytes in the open chunk.
  std::uint64_t open_chunk_bytes() const { return chunk_.size(); }
  std::uint64_t open_chunk_messages() const { return chunk_messages_; }
  const Statistics& statistics() const { return stats_; }
  const WriterOptions& options() const { return options_; }

 private:
  struct Sink;
  void require_open(const char* what) const;
  void write_magic_and_header();
  void emit(std::span<const std::uint8_t> bytes);  // to the file, data CRC and position
  void emit_record(Opcode op, std::span<const std::uint8_t> content);
  void emit_buffered();
  void sync();
  void write_summary_and_footer();

  WriterOptions options_;
  std::unique_ptr<Sink> sink_;
  bool closed_ = false;
  bool failed_ = false;  // a write failed: nothing more is written
  std::uint64_t position_ = 0;
  std::uint32_t data_crc_ = 0;
  bool in_summary_ = false;
  std::uint32_t summary_crc_ = 0;
  std::vector<std::uint8_t> out_;    // records not yet handed to the sink
  std::vector<std::uint8_t> chunk_;  // uncompressed records of the open chunk
  std::vector<std::uint8_t> compressed_;
  std::uint64_t chunk_messages_ = 0;
  std::uint64_t chunk_start_time_ = 0;
  std::uint64_t chunk_end_time_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  Statistics stats_;
  void* zstd_ = nullptr;  // ZSTD_CCtx*
};

// ---- reader ----------------------------------------------------------------

struct ReaderOptions {
  bool verify_crcs = true;  ///< chunk, attachment, summary (and data in recover())
  /// Records longer than this are refused before anything is allocated.
  std::uint64_t max_record_bytes = std::uint64_t{1} << 30;
  /// Chunks that claim a larger uncompressed size are refused.
  std::uint64_t max_chunk_uncompressed_bytes = std::uint64_t{256} << 20;
};

/// Random-access bytes: a file (pread) or memory.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual std::uint64_t size() const = 0;
  /// The bytes [offset, offset + n), which the caller has checked lie inside
  /// size(). Memory: a view into it; file: read into `scratch`.
  virtual std::span<const std::uint8_t> view(std::uint64_t offset, std::size_t n,
                                             std::vector<std::uint8_t>& scratch) const = 0;
};

std::unique_ptr<ByteSource> file_source(const std::filesystem::path& path);  // throws McapError
/// `bytes` must outlive the source.
std::unique_ptr<ByteSource> memory_source(std::span<const std::uint8_t> bytes);

/// Reads a complete file through its summary: header, footer, summary section
/// (schemas, channels, statistics, chunk/metadata/attachment indexes, summary
/// offsets), all checked when opened (summary CRC, group offsets, every
/// channel's schema known, chunk indexes inside the data section).
class McapReader {
 public:
  /// Throws McapError; a file without a footer or summary says so (read it
  /// with recover()).
  static McapReader open(const std::filesystem::path& path, ReaderOptions options = {});
  static McapReader open(std::unique_ptr<ByteSource> source, ReaderOptions options = {});

  const Header& header() const { return header_; }
  const Footer& footer() const { return footer_; }
  const std::map<std::uint16_t, Schema>& schemas() const { return schemas_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }
  const std::optional<Statistics>& statistics() const { return statistics_; }
  const std::vector<ChunkIndex>& chunk_indexes() const { return chunk_indexes_; }
  const std::vector<MetadataIndex>& metadata_indexes() const { return metadata_indexes_; }
  const std::vector<AttachmentIndex>& attachment_indexes() const { return attachment_indexes_; }
  const std::vector<SummaryOffset>& summary_offsets() const { return summary_offsets_; }
  std::uint64_t data_end_offset() const { return data_end_offset_; }
  std::uint32_t data_section_crc() const { return data_section_crc_; }
  std::uint64_t file_size() const;

  /// Every message, chunk by chunk in chunk-index order and in each chunk as
  /// stored. Each chunk is checked against its index (offset, length,
  /// compression, sizes) and its CRC before any of its messages is delivered.
  void for_each_message(const std::function<void(const MessageView&)>& visit) const;
  /// The uncompressed records of one chunk (checked as above).
  std::vector<std::uint8_t> read_chunk(const ChunkIndex& index) const;
  Metadata read_metadata(const MetadataIndex& index) const;
  Attachment read_attachment(const AttachmentIndex& index) const;  ///< CRC checked

  /// Everything the summary does not prove by itself, throwing McapError at
  /// the first mismatch: the data section CRC; each chunk's Message Index
  /// records (present for exactly the channels in the chunk, each entry
  /// pointing at a Message of that channel and log time, no message left
  /// out); chunk start/end times; the Statistics record against a recount.
  void validate() const;

 private:
  McapReader() = default;
  void load_summary();

  ReaderOptions options_;
  std::shared_ptr<ByteSource> source_;
  Header header_;
  Footer footer_;
  std::uint64_t data_end_offset_ = 0;
  std::uint32_t data_section_crc_ = 0;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::optional<Statistics> statistics_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<SummaryOffset> summary_offsets_;
};

// ---- recovery --------------------------------------------------------------

struct RecoveredChunk {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t message_count = 0;
  std::string compression;
};

struct RecoveryReport {
  Header header;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<RecoveredChunk> chunks;  ///< every complete, CRC-checked chunk
  std::vector<Metadata> metadata;
  std::vector<AttachmentIndex> attachments;  ///< complete, CRC-checked attachments
  std::uint64_t message_count = 0;           ///< messages delivered (in chunks and outside)
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
  /// Offset just past the last complete record that was accepted.
  std::uint64_t valid_bytes = 0;
  /// The scan reached Data End (whose CRC, when not 0, matched).
  bool reached_data_end = false;
  /// Empty when the scan reached Data End; otherwise why it stopped, naming
  /// the offset and the record ("... truncated ..."); also in stop_offset.
  std::string stop_reason;
  std::uint64_t stop_offset = 0;
};

/// Reads a file record by record from its start, without using the summary
/// or footer (a recording cut short by a crash or power loss). Every message
/// of every complete chunk (and every complete Message record outside chunks)
/// is passed to `visit`, a chunk only once it has been read whole and its CRC
/// checked. The scan stops at Data End or at the first truncated or corrupt
/// record, which the report names. Throws McapError only when the file does
/// not even start with the magic and a Header.
RecoveryReport recover(const ByteSource& source,
                       const std::function<void(const MessageView&)>& visit = {},
                       ReaderOptions options = {});
RecoveryReport recover(const std::filesystem::path& path,
                       const std::function<void(const MessageView&)>& visit = {},
                       ReaderOptions options = {});

}  // namespace craned::record::mcap
