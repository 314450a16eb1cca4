// McapReader (through the summary) and recover() (record by record).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <set>
#include <type_traits>

#include "bytes.hpp"

namespace craned::record::mcap {

using namespace detail;

namespace {

constexpr std::uint64_t kFooterRecordBytes = 1 + 8 + 8 + 8 + 4;
constexpr std::uint64_t kDataEndRecordBytes = 1 + 8 + 4;

class MemorySource final : public ByteSource {
 public:
  explicit MemorySource(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  std::uint64_t size() const override { return bytes_.size(); }
  std::span<const std::uint8_t> view(std::uint64_t offset, std::size_t n,
                                     std::vector<std::uint8_t>& /*scratch*/) const override {
    return bytes_.subspan(static_cast<std::size_t>(offset), n);
  }

 private:
  std::span<const std::uint8_t> bytes_;
};

class FileSource final : public ByteSource {
 public:
  explicit FileSource(const std::filesystem::path& path) : path_(path.string()) {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) throw McapError(0, "", "opening " + path_ + ": " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd_, &st) != 0) {
      const int e = errno;
      ::close(fd_);
      throw McapError(0, "", "stat " + path_ + ": " + std::strerror(e));
    }
    size_ = static_cast<std::uint64_t>(st.st_size);
  }
  ~FileSource() override { ::close(fd_); }
  FileSource(const FileSource&) = delete;
  FileSource& operator=(const FileSource&) = delete;

  std::uint64_t size() const override { return size_; }
  std::span<const std::uint8_t> view(std::uint64_t offset, std::size_t n,
                                     std::vector<std::uint8_t>& scratch) const override {
    scratch.resize(n);
    std::size_t done = 0;
    while (done < n) {
      const ssize_t r =
          ::pread(fd_, scratch.data() + done, n - done, static_cast<off_t>(offset + done));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0)
        throw McapError(offset + done, "", "reading " + path_ + ": " + std::strerror(errno));
      if (r == 0) {
        throw McapError(offset + done, "", "reading " + path_ + ": the file shrank while read");
      }
      done += static_cast<std::size_t>(r);
    }
    return {scratch.data(), n};
  }

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

std::string hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08X", v);
  return b;
}

/// Frames the record at `offset`, which must end by `end`. Throws McapError
/// (truncated, absurd length) naming the record.
RecordFrame frame_at(const ByteSource& src, std::uint64_t offset, std::uint64_t end,
                     const ReaderOptions& options, std::vector<std::uint8_t>& scratch,
                     bool with_header_bytes = false) {
  if (offset > end || end - offset < 9) {
    throw McapError(offset, "record",
                    "truncated: " + std::to_string(offset > end ? 0 : end - offset) +
                        " bytes left, a record needs at least 9 (opcode and length)");
  }
  std::vector<std::uint8_t> head_scratch;
  const auto head = src.view(offset, 9, head_scratch);
  RecordFrame f;
  f.opcode = head[0];
  f.offset = offset;
  f.content_length = get_u64(head.data() + 1);
  const std::string& name = record_name(f.opcode);
  if (f.content_length > options.max_record_bytes) {
    throw McapError(offset, name,
                    "content length " + std::to_string(f.content_length) +
                        " exceeds the reader's limit of " +
                        std::to_string(options.max_record_bytes) + " bytes");
  }
  if (f.content_length > end - offset - 9) {
    throw McapError(offset, name,
                    "truncated: content length " + std::to_string(f.content_length) + ", only " +
                        std::to_string(end - offset - 9) + " bytes left");
  }
  if (with_header_bytes) {
    const auto all = src.view(offset, static_cast<std::size_t>(9 + f.content_length), scratch);
    f.content = all.subspan(9);
  } else {
    f.content = src.view(offset + 9, static_cast<std::size_t>(f.content_length), scratch);
  }
  return f;
}

Cursor cursor_of(const RecordFrame& f) {
  return Cursor(f.content, f.offset + 9, record_name(f.opcode), f.offset);
}

void expect_opcode(const RecordFrame& f, Opcode op, const std::string& why) {
  if (f.opcode != static_cast<std::uint8_t>(op)) {
    throw McapError(f.offset, record_name(f.opcode),
                    "expected a " + opcode_name(static_cast<std::uint8_t>(op)) + " record " + why);
  }
}

void check_magic(const ByteSource& src, std::uint64_t offset, const std::string& where) {
  std::vector<std::uint8_t> scratch;
  if (src.size() < offset + sizeof kMagic) {
    throw McapError(
        offset, "",
        "no " + where + " magic: the file has " + std::to_string(src.size()) + " bytes");
  }
  const auto m = src.view(offset, sizeof kMagic, scratch);
  if (!std::equal(m.begin(), m.end(), std::begin(kMagic))) {
    throw McapError(offset, "", "not the MCAP " + where + " magic (0x89 'MCAP0' CR LF)");
  }
}

template <typename Map, typename Value>
void insert_unique(Map& map, const Value& v, std::uint64_t offset, const char* what) {
  auto [it, inserted] = map.emplace(v.id, v);
  if (!inserted) {
    const Value& old = it->second;
    bool same = false;
    if constexpr (std::is_same_v<Value, Schema>) {
      same = old.name == v.name && old.encoding == v.encoding && old.data == v.data;
    } else {
      same = old.schema_id == v.schema_id && old.topic == v.topic &&
             old.message_encoding == v.message_encoding && old.metadata == v.metadata;
    }
    if (!same) {
      throw McapError(
          offset, std::string(what) + " record",
          std::string(what) + " id " + std::to_string(v.id) + " was already defined differently");
    }
  }
}

}  // namespace

std::unique_ptr<ByteSource> file_source(const std::filesystem::path& path) {
  return std::make_unique<FileSource>(path);
}
std::unique_ptr<ByteSource> memory_source(std::span<const std::uint8_t> bytes) {
  return std::make_unique<MemorySource>(bytes);
}

// ---- McapReader --------------------------------------------------------------

McapReader McapReader::open(const std::filesystem::path& path, ReaderOptions options) {
  return open(file_source(path), options);
}

McapReader McapReader::open(std::unique_ptr<ByteSource> source, ReaderOptions options) {
  McapReader r;
  r.options_ = options;
  r.source_ = std::move(source);
  r.load_summary();
  return r;
}

std::uint64_t McapReader::file_size() const {
  return source_->size();
}

void McapReader::load_summary() {
  const ByteSource& src = *source_;
  const std::uint64_t size = src.size();
  std::vector<std::uint8_t> scratch;
  check_magic(src, 0, "leading");
  const RecordFrame hf = frame_at(src, sizeof kMagic, size, options_, scratch);
  expect_opcode(hf, Opcode::kHeader, "right after the magic");
  Cursor hc = cursor_of(hf);
  header_ = parse_header(hc);
  const std::uint64_t header_end = hf.offset + hf.total_length();

  if (size < header_end + kFooterRecordBytes + sizeof kMagic) {
    throw McapError(header_end, "",
                    "no footer: the file ends " + std::to_string(size - header_end) +
                        " bytes after the Header (cut short? recover() reads it)");
  }
  const std::uint64_t magic_at = size - sizeof kMagic;
  try {
    check_magic(src, magic_at, "closing");
  } catch (const McapError& e) {
    throw McapError(magic_at, "",
                    std::string("no closing magic: the file is incomplete (cut short? recover() "
                                "reads it): ") +
                        e.what());
  }
  const std::uint64_t footer_at = magic_at - kFooterRecordBytes;
  const RecordFrame ff = frame_at(src, footer_at, magic_at, options_, scratch);
  expect_opcode(ff, Opcode::kFooter, "before the closing magic");
  if (ff.content_length != 20) {
    throw McapError(footer_at, "Footer record",
                    "content length " + std::to_string(ff.content_length) + ", must be 20");
  }
  Cursor fc = cursor_of(ff);
  footer_ = parse_footer(fc);
  if (footer_.summary_start == 0) {
    throw McapError(footer_at, "Footer record",
                    "summary_start = 0: the file has no summary section (recover() reads it)");
  }
  if (footer_.summary_start < header_end + kDataEndRecordBytes ||
      footer_.summary_start > footer_at) {
    throw McapError(footer_at, "Footer record",
                    "summary_start " + std::to_string(footer_.summary_start) + " outside [" +
                        std::to_string(header_end + kDataEndRecordBytes) + ", " +
                        std::to_string(footer_at) + "]");
  }
  if (footer_.summary_offset_start != 0 && (footer_.summary_offset_start < footer_.summary_start ||
                                            footer_.summary_offset_start > footer_at)) {
    throw McapError(footer_at, "Footer record",
                    "summary_offset_start " + std::to_string(footer_.summary_offset_start) +
                        " outside [summary_start " + std::to_string(footer_.summary_start) +
                        ", footer " + std::to_string(footer_at) + "]");
  }

  data_end_offset_ = footer_.summary_start - kDataEndRecordBytes;
  const RecordFrame de = frame_at(src, data_end_offset_, footer_.summary_start, options_, scratch);
  expect_opcode(de, Opcode::kDataEnd, "right before summary_start");
  Cursor dc = cursor_of(de);
  data_section_crc_ = parse_data_end(dc);

  const std::uint64_t summary_end =
      footer_.summary_offset_start != 0 ? footer_.summary_offset_start : footer_at;
  if (options_.verify_crcs && footer_.summary_crc != 0) {
    const auto bytes =
        src.view(footer_.summary_start,
                 static_cast<std::size_t>(footer_at + 25 - footer_.summary_start), scratch);
    const std::uint32_t crc = crc32(bytes);
    if (crc != footer_.summary_crc) {
      throw McapError(footer_at, "Footer record",
                      "summary_crc mismatch: the summary has CRC " + hex32(crc) + ", stored " +
                          hex32(footer_.summary_crc));
    }
  }

  // Summary records, grouped by opcode; then the summary offsets.
  struct Run {
    std::uint64_t start, length;
  };
  std::map<std::uint8_t, Run> runs;
  std::uint8_t last_op = 0;
  std::uint64_t pos = footer_.summary_start;
  while (pos < summary_end) {
    const RecordFrame f = frame_at(src, pos, summary_end, options_, scratch);
    Cursor c = cursor_of(f);
    if (f.opcode != last_op) {
      if (runs.count(f.opcode) != 0) {
        c.fail("the summary's " + opcode_name(f.opcode) +
               " records are not grouped together (the spec requires it)");
      }
      runs[f.opcode] = {pos, 0};
      last_op = f.opcode;
    }
    runs[f.opcode].length += f.total_length();
    switch (static_cast<Opcode>(f.opcode)) {
      case Opcode::kSchema: {
        const Schema s = parse_schema(c);
        if (s.id == 0) c.fail("schema id 0 is invalid");
        insert_unique(schemas_, s, pos, "Schema");
        break;
      }
      case Opcode::kChannel:
        insert_unique(channels_, parse_channel(c), pos, "Channel");
        break;
      case Opcode::kStatistics:
        if (statistics_) c.fail("a second Statistics record");
        statistics_ = parse_statistics(c);
        break;
      case Opcode::kChunkIndex: {
        ChunkIndex ci = parse_chunk_index(c);
        if (ci.chunk_start_offset < header_end || ci.chunk_length < 9 ||
            ci.chunk_start_offset > data_end_offset_ ||
            ci.chunk_length > data_end_offset_ - ci.chunk_start_offset) {
          c.fail("chunk at " + std::to_string(ci.chunk_start_offset) + " length " +
                 std::to_string(ci.chunk_length) + " lies outside the data section [" +
                 std::to_string(header_end) + ", " + std::to_string(data_end_offset_) + ")");
        }
        const std::uint64_t mi_start = ci.chunk_start_offset + ci.chunk_length;
        if (ci.message_index_length > data_end_offset_ - mi_start) {
          c.fail("message_index_length " + std::to_string(ci.message_index_length) +
                 " runs past the data section");
        }
        for (const auto& [ch, off] : ci.message_index_offsets) {
          if (off < mi_start || off >= mi_start + ci.message_index_length) {
            c.fail("message index of channel " + std::to_string(ch) + " at " + std::to_string(off) +
                   " outside the chunk's message indexes [" + std::to_string(mi_start) + ", " +
                   std::to_string(mi_start + ci.message_index_length) + ")");
          }
        }
        chunk_indexes_.push_back(std::move(ci));
        break;
      }
      case Opcode::kMetadataIndex: {
        MetadataIndex mi = parse_metadata_index(c);
        if (mi.offset < header_end || mi.length < 9 || mi.offset > data_end_offset_ ||
            mi.length > data_end_offset_ - mi.offset) {
          c.fail("metadata at " + std::to_string(mi.offset) + " lies outside the data section");
        }
        metadata_indexes_.push_back(std::move(mi));
        break;
      }
      case Opcode::kAttachmentIndex: {
        AttachmentIndex ai = parse_attachment_index(c);
        if (ai.offset < header_end || ai.length < 9 || ai.offset > data_end_offset_ ||
            ai.length > data_end_offset_ - ai.offset) {
          c.fail("attachment at " + std::to_string(ai.offset) + " lies outside the data section");
        }
        attachment_indexes_.push_back(std::move(ai));
        break;
      }
      case Opcode::kHeader:
      case Opcode::kFooter:
      case Opcode::kMessage:
      case Opcode::kChunk:
      case Opcode::kMessageIndex:
      case Opcode::kAttachment:
      case Opcode::kMetadata:
      case Opcode::kDataEnd:
      case Opcode::kSummaryOffset:
        c.fail("this record may not appear in the summary section" +
               std::string(f.opcode == static_cast<std::uint8_t>(Opcode::kSummaryOffset)
                               ? " (before summary_offset_start)"
                               : ""));
      default:
        if (f.opcode == 0) c.fail("opcode 0x00 is not valid");
        break;  // unknown: skipped
    }
    pos += f.total_length();
  }
  for (const auto& [id, ch] : channels_) {
    if (ch.schema_id != 0 && schemas_.count(ch.schema_id) == 0) {
      throw McapError(runs[static_cast<std::uint8_t>(Opcode::kChannel)].start, "Channel record",
                      "channel " + std::to_string(id) + " (" + ch.topic + ") names schema " +
                          std::to_string(ch.schema_id) + ", which the summary does not hold");
    }
  }
  if (footer_.summary_offset_start != 0) {
    pos = footer_.summary_offset_start;
    while (pos < footer_at) {
      const RecordFrame f = frame_at(src, pos, footer_at, options_, scratch);
      Cursor c = cursor_of(f);
      if (f.opcode == static_cast<std::uint8_t>(Opcode::kSummaryOffset)) {
        const SummaryOffset so = parse_summary_offset(c);
        const auto it = runs.find(so.group_opcode);
        if (it == runs.end() || it->second.start != so.group_start ||
            it->second.length != so.group_length) {
          c.fail("group " + opcode_name(so.group_opcode) + " at " + std::to_string(so.group_start) +
                 " length " + std::to_string(so.group_length) + " does not match the summary (" +
                 (it == runs.end() ? std::string("no such group")
                                   : "at " + std::to_string(it->second.start) + " length " +
                                         std::to_string(it->second.length)) +
                 ")");
        }
        summary_offsets_.push_back(so);
      } else if (f.opcode == 0 || f.opcode <= static_cast<std::uint8_t>(Opcode::kDataEnd)) {
        c.fail("only Summary Offset records may follow summary_offset_start");
      }
      pos += f.total_length();
    }
  }
}

std::vector<std::uint8_t> McapReader::read_chunk(const ChunkIndex& index) const {
  std::vector<std::uint8_t> scratch;
  const RecordFrame f =
      frame_at(*source_, index.chunk_start_offset, data_end_offset_, options_, scratch);
  expect_opcode(f, Opcode::kChunk, "at the offset its Chunk Index gives");
  Cursor c = cursor_of(f);
  if (f.total_length() != index.chunk_length) {
    c.fail("record length " + std::to_string(f.total_length()) + " differs from its index's " +
           std::to_string(index.chunk_length));
  }
  const ChunkRecord chunk = parse_chunk(c);
  if (chunk.compression != index.compression || chunk.records.size() != index.compressed_size ||
      chunk.uncompressed_size != index.uncompressed_size ||
      chunk.message_start_time != index.message_start_time ||
      chunk.message_end_time != index.message_end_time) {
    c.fail("compression, sizes or times differ from its Chunk Index");
  }
  std::vector<std::uint8_t> out;
  decode_chunk_records(chunk, f.offset, options_, out);
  return out;
}

void McapReader::for_each_message(const std::function<void(const MessageView&)>& visit) const {
  for (const ChunkIndex& ci : chunk_indexes_) {
    const std::vector<std::uint8_t> records = read_chunk(ci);
    ChunkVisitor v;
    v.message = [&](const MessageRecord& m, std::uint64_t offset) {
      const auto it = channels_.find(m.channel_id);
      if (it == channels_.end()) {
        throw McapError(offset, "Message record",
                        "channel " + std::to_string(m.channel_id) + " is not in the summary");
      }
      MessageView view{&it->second,    m.sequence, m.log_time,
                       m.publish_time, m.data,     ci.chunk_start_offset};
      if (visit) visit(view);
    };
    walk_chunk(records, ci.chunk_start_offset, v);
  }
}

Metadata McapReader::read_metadata(const MetadataIndex& index) const {
  std::vector<std::uint8_t> scratch;
  const RecordFrame f = frame_at(*source_, index.offset, data_end_offset_, options_, scratch);
  expect_opcode(f, Opcode::kMetadata, "at the offset its Metadata Index gives");
  Cursor c = cursor_of(f);
  if (f.total_length() != index.length) c.fail("record length differs from its index");
  Metadata m = parse_metadata(c);
  if (m.name != index.name) c.fail("name \"" + m.name + "\" differs from its index's");
  return m;
}

Attachment McapReader::read_attachment(const AttachmentIndex& index) const {
  std::vector<std::uint8_t> scratch;
  const RecordFrame f = frame_at(*source_, index.offset, data_end_offset_, options_, scratch);
  expect_opcode(f, Opcode::kAttachment, "at the offset its Attachment Index gives");
  Cursor c = cursor_of(f);
  if (f.total_length() != index.length) c.fail("record length differs from its index");
  Attachment a = parse_attachment(c, options_.verify_crcs);
  if (a.name != index.name || a.data.size() != index.data_size) {
    c.fail("name or data size differs from its index");
  }
  return a;
}

void McapReader::validate() const {
  const ByteSource& src = *source_;
  std::vector<std::uint8_t> scratch;
  if (data_section_crc_ != 0) {
    std::uint32_t crc = 0;
    constexpr std::uint64_t kStep = 1u << 20;
    for (std::uint64_t at = 0; at < data_end_offset_; at += kStep) {
      const auto n = static_cast<std::size_t>(std::min(kStep, data_end_offset_ - at));
      const auto bytes = src.view(at, n, scratch);
      crc = crc32(crc, bytes.data(), bytes.size());
    }
    if (crc != data_section_crc_) {
      throw McapError(data_end_offset_, "Data End record",
                      "data_section_crc mismatch: the data section has CRC " + hex32(crc) +
                          ", stored " + hex32(data_section_crc_));
    }
  }
  Statistics count;
  count.schema_count = static_cast<std::uint16_t>(schemas_.size());
  count.channel_count = static_cast<std::uint32_t>(channels_.size());
  count.chunk_count = static_cast<std::uint32_t>(chunk_indexes_.size());
  count.metadata_count = static_cast<std::uint32_t>(metadata_indexes_.size());
  count.attachment_count = static_cast<std::uint32_t>(attachment_indexes_.size());
  for (const ChunkIndex& ci : chunk_indexes_) {
    const std::string where = "Chunk record";
    const std::vector<std::uint8_t> records = read_chunk(ci);
    std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> actual;
    std::uint64_t first = 0, last = 0, n = 0;
    ChunkVisitor v;
    v.message = [&](const MessageRecord& m, std::uint64_t offset) {
      if (channels_.count(m.channel_id) == 0) {
        throw McapError(
            ci.chunk_start_offset, where,
            "message on channel " + std::to_string(m.channel_id) + ", which is not in the summary");
      }
      actual[m.channel_id].emplace_back(m.log_time, offset);
      first = n == 0 ? m.log_time : std::min(first, m.log_time);
      last = n == 0 ? m.log_time : std::max(last, m.log_time);
      ++n;
      if (count.message_count == 0) {
        count.message_start_time = count.message_end_time = m.log_time;
      } else {
        count.message_start_time = std::min(count.message_start_time, m.log_time);
        count.message_end_time = std::max(count.message_end_time, m.log_time);
      }
      ++count.message_count;
      ++count.channel_message_counts[m.channel_id];
    };
    walk_chunk(records, ci.chunk_start_offset, v);
    if (n > 0 && (first != ci.message_start_time || last != ci.message_end_time)) {
      throw McapError(ci.chunk_start_offset, where,
                      "messages span log times [" + std::to_string(first) + ", " +
                          std::to_string(last) + "], the chunk says [" +
                          std::to_string(ci.message_start_time) + ", " +
                          std::to_string(ci.message_end_time) + "]");
    }
    if (n > 0 && ci.message_index_offsets.empty()) {
      throw McapError(ci.chunk_start_offset, where, "the chunk has messages but no message index");
    }
    std::set<std::uint16_t> indexed;
    for (const auto& [channel, offset] : ci.message_index_offsets) {
      const RecordFrame f = frame_at(src, offset, data_end_offset_, options_, scratch);
      expect_opcode(f, Opcode::kMessageIndex, "at the offset the Chunk Index gives");
      Cursor c = cursor_of(f);
      MessageIndexRecord mi = parse_message_index(c);
      if (mi.channel_id != channel) {
        c.fail("channel " + std::to_string(mi.channel_id) + ", the Chunk Index says " +
               std::to_string(channel));
      }
      auto want = actual[channel];
      std::sort(want.begin(), want.end());
      std::sort(mi.entries.begin(), mi.entries.end());
      if (want != mi.entries) {
        c.fail("its " + std::to_string(mi.entries.size()) + " entries do not match the chunk's " +
               std::to_string(want.size()) + " messages on channel " + std::to_string(channel) +
               " (log time, offset)");
      }
      indexed.insert(channel);
    }
    for (const auto& [channel, entries] : actual) {
      if (!entries.empty() && indexed.count(channel) == 0) {
        throw McapError(ci.chunk_start_offset, where,
                        "channel " + std::to_string(channel) + " has " +
                            std::to_string(entries.size()) + " messages but no Message Index");
      }
    }
  }
  if (statistics_) {
    const Statistics& s = *statistics_;
    auto check = [&](const char* field, std::uint64_t stored, std::uint64_t counted) {
      if (stored != counted) {
        throw McapError(footer_.summary_start, "Statistics record",
                        std::string("field ") + field + " = " + std::to_string(stored) +
                            ", the file holds " + std::to_string(counted));
      }
    };
    check("message_count", s.message_count, count.message_count);
    check("schema_count", s.schema_count, count.schema_count);
    check("channel_count", s.channel_count, count.channel_count);
    check("chunk_count", s.chunk_count, count.chunk_count);
    check("metadata_count", s.metadata_count, count.metadata_count);
    check("attachment_count", s.attachment_count, count.attachment_count);
    check("message_start_time", s.message_start_time, count.message_start_time);
    check("message_end_time", s.message_end_time, count.message_end_time);
    if (!s.channel_message_counts.empty() &&
        s.channel_message_counts != count.channel_message_counts) {
      throw McapError(footer_.summary_start, "Statistics record",
                      "field channel_message_counts differs from the messages in the chunks");
    }
  }
}

// ---- recover -------------------------------------------------------------------

RecoveryReport recover(const std::filesystem::path& path,
                       const std::function<void(const MessageView&)>& visit,
                       ReaderOptions options) {
  const auto src = file_source(path);
  return recover(*src, visit, options);
}

RecoveryReport recover(const ByteSource& src, const std::function<void(const MessageView&)>& visit,
                       ReaderOptions options) {
  RecoveryReport report;
  const std::uint64_t size = src.size();
  std::vector<std::uint8_t> scratch;
  check_magic(src, 0, "leading");
  std::uint32_t crc = crc32(0, kMagic, sizeof kMagic);
  {
    const RecordFrame hf = frame_at(src, sizeof kMagic, size, options, scratch, true);
    expect_opcode(hf, Opcode::kHeader, "right after the magic");
    Cursor hc = cursor_of(hf);
    report.header = parse_header(hc);
    crc = crc32(crc, hf.content.data() - 9, static_cast<std::size_t>(hf.total_length()));
    report.valid_bytes = hf.offset + hf.total_length();
  }
  std::vector<std::uint8_t> records;
  std::vector<MessageRecord> pending;  // messages of the record just read
  std::uint64_t pending_chunk = 0;
  std::uint64_t pos = report.valid_bytes;
  auto stop = [&](std::uint64_t at, const std::string& why) {
    report.stop_offset = at;
    report.stop_reason = why;
    return report;
  };
  while (true) {
    if (pos == size) {
      return stop(pos, "MCAP offset " + std::to_string(pos) +
                           ": the file ends without Data End (no summary or footer: the recording "
                           "was cut short)");
    }
    RecordFrame f;
    try {
      f = frame_at(src, pos, size, options, scratch, true);
    } catch (const McapError& e) {
      return stop(pos, e.what());
    }
    try {
      Cursor c = cursor_of(f);
      switch (static_cast<Opcode>(f.opcode)) {
        case Opcode::kSchema: {
          const Schema s = parse_schema(c);
          if (s.id != 0) insert_unique(report.schemas, s, pos, "Schema");
          break;
        }
        case Opcode::kChannel: {
          const Channel ch = parse_channel(c);
          if (ch.schema_id != 0 && report.schemas.count(ch.schema_id) == 0) {
            c.fail("channel " + std::to_string(ch.id) + " names schema " +
                   std::to_string(ch.schema_id) + ", not defined before it");
          }
          insert_unique(report.channels, ch, pos, "Channel");
          break;
        }
        case Opcode::kMessage: {
          const MessageRecord m = parse_message(c);
          const auto it = report.channels.find(m.channel_id);
          if (it == report.channels.end()) {
            c.fail("channel " + std::to_string(m.channel_id) + " is not defined before it");
          }
          pending.push_back(m);
          pending_chunk = 0;
          break;
        }
        case Opcode::kChunk: {
          const ChunkRecord chunk = parse_chunk(c);
          decode_chunk_records(chunk, pos, options, records);
          // Read the whole chunk before accepting any of it: definitions in
          // it are kept aside until it has been read.
          std::map<std::uint16_t, Schema> schemas;
          std::map<std::uint16_t, Channel> channels;
          std::vector<MessageRecord> messages;
          ChunkVisitor v;
          v.schema = [&](const Schema& s) {
            if (s.id == 0) return;
            if (const auto it = report.schemas.find(s.id); it != report.schemas.end()) {
              insert_unique(schemas, it->second, pos, "Schema");
            }
            insert_unique(schemas, s, pos, "Schema");
          };
          v.channel = [&](const Channel& ch) {
            if (ch.schema_id != 0 && report.schemas.count(ch.schema_id) == 0 &&
                schemas.count(ch.schema_id) == 0) {
              throw McapError(pos, "Channel record",
                              "channel " + std::to_string(ch.id) + " names schema " +
                                  std::to_string(ch.schema_id) + ", not defined before it");
            }
            if (const auto it = report.channels.find(ch.id); it != report.channels.end()) {
              insert_unique(channels, it->second, pos, "Channel");
            }
            insert_unique(channels, ch, pos, "Channel");
          };
          v.message = [&](const MessageRecord& m, std::uint64_t offset) {
            if (report.channels.count(m.channel_id) == 0 && channels.count(m.channel_id) == 0) {
              throw McapError(
                  offset, "Message record",
                  "channel " + std::to_string(m.channel_id) + " is not defined before it");
            }
            if (m.log_time < chunk.message_start_time || m.log_time > chunk.message_end_time) {
              throw McapError(offset, "Message record",
                              "log_time " + std::to_string(m.log_time) + " outside the chunk's [" +
                                  std::to_string(chunk.message_start_time) + ", " +
                                  std::to_string(chunk.message_end_time) + "]");
            }
            messages.push_back(m);
          };
          walk_chunk(records, pos, v);
          report.schemas.merge(schemas);
          report.channels.merge(channels);
          report.chunks.push_back({pos, f.total_length(), chunk.message_start_time,
                                   chunk.message_end_time, messages.size(), chunk.compression});
          pending = std::move(messages);
          pending_chunk = pos;
          break;
        }
        case Opcode::kMessageIndex:
          (void)parse_message_index(c);
          break;
        case Opcode::kAttachment: {
          const Attachment a = parse_attachment(c, options.verify_crcs);
          report.attachments.push_back({pos, f.total_length(), a.log_time, a.create_time,
                                        a.data.size(), a.name, a.media_type});
          break;
        }
        case Opcode::kMetadata:
          report.metadata.push_back(parse_metadata(c));
          break;
        case Opcode::kDataEnd: {
          const std::uint32_t stored = parse_data_end(c);
          if (options.verify_crcs && stored != 0 && stored != crc) {
            c.fail("data_section_crc mismatch: the data section has CRC " + hex32(crc) +
                   ", stored " + hex32(stored));
          }
          report.reached_data_end = true;
          report.valid_bytes = pos + f.total_length();
          report.stop_offset = report.valid_bytes;
          return report;
        }
        case Opcode::kHeader:
        case Opcode::kFooter:
        case Opcode::kChunkIndex:
        case Opcode::kAttachmentIndex:
        case Opcode::kStatistics:
        case Opcode::kMetadataIndex:
        case Opcode::kSummaryOffset:
          c.fail("this record may not appear in the data section");
        default:
          if (f.opcode == 0) c.fail("opcode 0x00 is not valid");
          break;  // unknown opcode: skipped
      }
    } catch (const McapError& e) {
      return stop(pos, e.what());
    }
    // Delivered outside the try: an exception of the visitor is the caller's.
    for (const MessageRecord& m : pending) {
      const Channel& ch = report.channels.at(m.channel_id);
      if (visit) visit({&ch, m.sequence, m.log_time, m.publish_time, m.data, pending_chunk});
      ++report.channel_message_counts[m.channel_id];
      ++report.message_count;
    }
    pending.clear();
    crc = crc32(crc, f.content.data() - 9, static_cast<std::size_t>(f.total_length()));
    pos += f.total_length();
    report.valid_bytes = pos;
  }
}

}  // namespace craned::record::mcap
