// McapWriter: the file layout is described in craned/record/mcap.hpp.
#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "bytes.hpp"

#ifndef CRANED_VERSION
#define CRANED_VERSION "unknown"
#endif

namespace craned::record::mcap {

using namespace detail;

namespace {
enum class CrcMode { kData, kSummary, kNone };
constexpr std::size_t kFlushBytes = 64 * 1024;

// The content of the records written twice (data section and summary).
void encode_schema(std::vector<std::uint8_t>& c, const Schema& s) {
  c.clear();
  put_u16(c, s.id);
  put_string(c, s.name);
  put_string(c, s.encoding);
  put_string(c, s.data);
}

void encode_channel(std::vector<std::uint8_t>& c, const Channel& ch) {
  c.clear();
  put_u16(c, ch.id);
  put_u16(c, ch.schema_id);
  put_string(c, ch.topic);
  put_string(c, ch.message_encoding);
  put_string_map(c, ch.metadata);
}
}  // namespace

struct McapWriter::Sink {
  int fd = -1;
  std::vector<std::uint8_t>* memory = nullptr;
  std::string path;
  CrcMode mode = CrcMode::kData;

  ~Sink() {
    if (fd >= 0) ::close(fd);
  }
  void write(const std::uint8_t* p, std::size_t n, std::uint64_t at) {
    if (memory != nullptr) {
      memory->insert(memory->end(), p, p + n);
      return;
    }
    while (n > 0) {
      const ssize_t w = ::write(fd, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        throw McapError(at, "", "writing " + path + ": " + std::strerror(errno));
      }
      p += w;
      n -= static_cast<std::size_t>(w);
      at += static_cast<std::uint64_t>(w);
    }
  }
  void sync(std::uint64_t at) {
    if (fd >= 0 && ::fdatasync(fd) != 0) {
      throw McapError(at, "", "fdatasync " + path + ": " + std::strerror(errno));
    }
  }
  void close(std::uint64_t at) {
    if (fd < 0) return;
    const int rc = ::close(fd);
    fd = -1;
    if (rc != 0) throw McapError(at, "", "closing " + path + ": " + std::strerror(errno));
  }
};

McapWriter::McapWriter(WriterOptions options) : options_(std::move(options)) {
  if (options_.library.empty()) options_.library = std::string("craned ") + CRANED_VERSION;
  if (options_.chunk_size_bytes == 0) {
    throw std::invalid_argument("McapWriter: chunk_size_bytes = 0: must be at least 1");
  }
  if (options_.zstd_level < 1 || options_.zstd_level > 19) {
    throw std::invalid_argument("McapWriter: zstd_level = " + std::to_string(options_.zstd_level) +
                                ": outside [1, 19]");
  }
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw
  }
  if (zstd_ != nullptr) ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_));
}

bool McapWriter::is_open() const {
  return sink_ != nullptr && !closed_;
}

void McapWriter::require_open(const char* what) const {
  if (!is_open()) throw std::invalid_argument(std::string("McapWriter::") + what + ": not open");
  if (failed_) {
    throw McapError(
        position_, "",
        std::string("McapWriter::") + what + ": an earlier write to " + sink_->path + " failed");
  }
}

void McapWriter::open(const std::filesystem::path& path, bool exclusive) {
  if (sink_ != nullptr) throw std::invalid_argument("McapWriter::open: already used");
  int flags = O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC;
  if (exclusive) flags |= O_EXCL;
  const int fd = ::open(path.c_str(), flags, 0644);
  if (fd < 0) throw McapError(0, "", "creating " + path.string() + ": " + std::strerror(errno));
  sink_ = std::make_unique<Sink>();
  sink_->fd = fd;
  sink_->path = path.string();
  write_magic_and_header();
}

void McapWriter::open_memory(std::vector<std::uint8_t>* out) {
  if (sink_ != nullptr) throw std::invalid_argument("McapWriter::open_memory: already used");
  if (out == nullptr) throw std::invalid_argument("McapWriter::open_memory: null buffer");
  sink_ = std::make_unique<Sink>();
  sink_->memory = out;
  sink_->path = "memory";
  write_magic_and_header();
}

void McapWriter::write_magic_and_header() {
  emit({kMagic, sizeof kMagic});
  std::vector<std::uint8_t> c;
  put_string(c, options_.profile);
  put_string(c, options_.library);
  emit_record(Opcode::kHeader, c);
  emit_buffered();
}

void McapWriter::emit(std::span<const std::uint8_t> bytes) {
  out_.insert(out_.end(), bytes.begin(), bytes.end());
  position_ += bytes.size();
  if (out_.size() >= kFlushBytes) emit_buffered();
}

void McapWriter::emit_record(Opcode op, std::span<const std::uint8_t> content) {
  std::uint8_t head[9];
  head[0] = static_cast<std::uint8_t>(op);
  for (int i = 0; i < 8; ++i) head[1 + i] = static_cast<std::uint8_t>(content.size() >> (8 * i));
  emit({head, sizeof head});
  emit(content);
}

void McapWriter::emit_buffered() {
  if (out_.empty()) return;
  const std::uint64_t at = position_ - out_.size();
  if (sink_->mode == CrcMode::kData) data_crc_ = crc32(data_crc_, out_.data(), out_.size());
  if (sink_->mode == CrcMode::kSummary) {
    summary_crc_ = crc32(summary_crc_, out_.data(), out_.size());
  }
  // Cleared before the write: after a failed write the bytes are not retried.
  std::vector<std::uint8_t> bytes;
  bytes.swap(out_);
  try {
    sink_->write(bytes.data(), bytes.size(), at);
  } catch (...) {
    failed_ = true;  // nothing more is written: the file stays readable by recover()
    throw;
  }
  bytes.clear();
  out_.swap(bytes);
}

void McapWriter::sync() {
  if (!options_.sync_each_chunk) return;
  try {
    sink_->sync(position_);
  } catch (...) {
    failed_ = true;
    throw;
  }
}

std::uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                     std::string_view data) {
  require_open("add_schema");
  for (const Schema& s : schemas_) {
    if (s.name == name && s.encoding == encoding && s.data == data) return s.id;
  }
  if (schemas_.size() >= 0xFFFF) throw std::invalid_argument("McapWriter: too many schemas");
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), std::string(name),
           std::string(encoding), std::string(data)};
  std::vector<std::uint8_t> c;
  encode_schema(c, s);
  emit_record(Opcode::kSchema, c);
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string_view topic,
                                      std::string_view message_encoding,
                                      const KeyValueMap& metadata) {
  require_open("add_channel");
  if (schema_id > schemas_.size()) {
    throw std::invalid_argument("McapWriter::add_channel: schema_id " + std::to_string(schema_id) +
                                " was not added");
  }
  if (channels_.size() >= 0xFFFF) throw std::invalid_argument("McapWriter: too many channels");
  Channel ch{static_cast<std::uint16_t>(channels_.size() + 1), schema_id, std::string(topic),
             std::string(message_encoding), metadata};
  std::vector<std::uint8_t> c;
  encode_channel(c, ch);
  emit_record(Opcode::kChannel, c);
  channels_.push_back(std::move(ch));
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return channels_.back().id;
}

void McapWriter::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                               std::uint64_t log_time, std::uint64_t publish_time,
                               std::string_view data) {
  write_message(channel_id, sequence, log_time, publish_time,
                std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(data.data()),
                                              data.size()));
}

void McapWriter::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                               std::uint64_t log_time, std::uint64_t publish_time,
                               std::span<const std::uint8_t> data) {
  require_open("write_message");
  if (channel_id == 0 || channel_id > channels_.size()) {
    throw std::invalid_argument("McapWriter::write_message: channel " + std::to_string(channel_id) +
                                " was not added");
  }
  const std::uint64_t offset = chunk_.size();
  put_u8(chunk_, static_cast<std::uint8_t>(Opcode::kMessage));
  put_u64(chunk_, 2 + 4 + 8 + 8 + data.size());
  put_u16(chunk_, channel_id);
  put_u32(chunk_, sequence);
  put_u64(chunk_, log_time);
  put_u64(chunk_, publish_time);
  put_bytes(chunk_, data.data(), data.size());
  chunk_index_[channel_id].emplace_back(log_time, offset);
  if (chunk_messages_ == 0) {
    chunk_start_time_ = chunk_end_time_ = log_time;
  } else {
    chunk_start_time_ = std::min(chunk_start_time_, log_time);
    chunk_end_time_ = std::max(chunk_end_time_, log_time);
  }
  ++chunk_messages_;
  if (stats_.message_count == 0) {
    stats_.message_start_time = stats_.message_end_time = log_time;
  } else {
    stats_.message_start_time = std::min(stats_.message_start_time, log_time);
    stats_.message_end_time = std::max(stats_.message_end_time, log_time);
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_size_bytes) flush_chunk();
}

void McapWriter::flush_chunk() {
  require_open("flush_chunk");
  if (chunk_messages_ == 0) return;
  const std::uint32_t crc = crc32(chunk_);
  std::span<const std::uint8_t> records(chunk_);
  if (options_.compression == Compression::kZstd) {
    if (zstd_ == nullptr) zstd_ = ZSTD_createCCtx();
    if (zstd_ == nullptr) throw McapError(position_, "Chunk record", "zstd: no memory");
    compressed_.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n =
        ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(zstd_), compressed_.data(), compressed_.size(),
                          chunk_.data(), chunk_.size(), options_.zstd_level);
    if (ZSTD_isError(n) != 0u) {
      throw McapError(position_, "Chunk record", std::string("zstd: ") + ZSTD_getErrorName(n));
    }
    records = std::span<const std::uint8_t>(compressed_.data(), n);
  }
  ChunkIndex index;
  index.message_start_time = chunk_start_time_;
  index.message_end_time = chunk_end_time_;
  index.chunk_start_offset = position_;
  index.compression = to_string(options_.compression);
  index.compressed_size = records.size();
  index.uncompressed_size = chunk_.size();

  std::vector<std::uint8_t> c;
  c.reserve(8 + 8 + 8 + 4 + 4 + index.compression.size() + 8);
  put_u64(c, chunk_start_time_);
  put_u64(c, chunk_end_time_);
  put_u64(c, chunk_.size());
  put_u32(c, crc);
  put_string(c, index.compression);
  put_u64(c, records.size());
  std::uint8_t head[9];
  head[0] = static_cast<std::uint8_t>(Opcode::kChunk);
  const std::uint64_t content_length = c.size() + records.size();
  for (int i = 0; i < 8; ++i) head[1 + i] = static_cast<std::uint8_t>(content_length >> (8 * i));
  emit({head, sizeof head});
  emit(c);
  emit(records);
  index.chunk_length = 9 + content_length;

  const std::uint64_t indexes_start = position_;
  for (auto& [channel, entries] : chunk_index_) {
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    index.message_index_offsets[channel] = position_;
    c.clear();
    put_u16(c, channel);
    put_u32(c, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [time, offset] : entries) {
      put_u64(c, time);
      put_u64(c, offset);
    }
    emit_record(Opcode::kMessageIndex, c);
  }
  index.message_index_length = position_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;

  chunk_.clear();
  chunk_index_.clear();
  chunk_messages_ = 0;
  emit_buffered();
  sync();
}

void McapWriter::write_metadata(std::string_view name, const KeyValueMap& metadata) {
  require_open("write_metadata");
  std::vector<std::uint8_t> c;
  put_string(c, name);
  put_string_map(c, metadata);
  metadata_indexes_.push_back({position_, 9 + c.size(), std::string(name)});
  emit_record(Opcode::kMetadata, c);
  ++stats_.metadata_count;
  emit_buffered();
  sync();
}

void McapWriter::write_attachment(std::string_view name, std::string_view media_type,
                                  std::uint64_t log_time, std::uint64_t create_time,
                                  std::span<const std::uint8_t> data) {
  require_open("write_attachment");
  std::vector<std::uint8_t> c;
  put_u64(c, log_time);
  put_u64(c, create_time);
  put_string(c, name);
  put_string(c, media_type);
  put_u64(c, data.size());
  put_bytes(c, data.data(), data.size());
  put_u32(c, crc32(c));
  attachment_indexes_.push_back({position_, 9 + c.size(), log_time, create_time, data.size(),
                                 std::string(name), std::string(media_type)});
  emit_record(Opcode::kAttachment, c);
  ++stats_.attachment_count;
  emit_buffered();
  sync();
}

void McapWriter::close() {
  if (!is_open()) return;
  if (failed_) {  // after an I/O error: leave the file as it is
    abandon();
    return;
  }
  flush_chunk();
  emit_buffered();
  write_summary_and_footer();
  emit_buffered();
  sync();
  closed_ = true;
  sink_->close(position_);
}

void McapWriter::abandon() noexcept {
  if (!is_open()) return;
  closed_ = true;
  out_.clear();
  if (sink_->fd >= 0) {
    ::close(sink_->fd);
    sink_->fd = -1;
  }
}

void McapWriter::write_summary_and_footer() {
  // Data End: covered by neither CRC.
  sink_->mode = CrcMode::kNone;
  std::vector<std::uint8_t> c;
  put_u32(c, data_crc_);
  emit_record(Opcode::kDataEnd, c);
  emit_buffered();

  sink_->mode = CrcMode::kSummary;
  const std::uint64_t summary_start = position_;
  std::vector<SummaryOffset> groups;
  auto group = [&](Opcode op, auto&& write_all) {
    const std::uint64_t start = position_;
    write_all();
    if (position_ > start) {
      groups.push_back({static_cast<std::uint8_t>(op), start, position_ - start});
    }
  };
  group(Opcode::kSchema, [&] {
    for (const Schema& s : schemas_) {
      encode_schema(c, s);
      emit_record(Opcode::kSchema, c);
    }
  });
  group(Opcode::kChannel, [&] {
    for (const Channel& ch : channels_) {
      encode_channel(c, ch);
      emit_record(Opcode::kChannel, c);
    }
  });
  group(Opcode::kStatistics, [&] {
    c.clear();
    put_u64(c, stats_.message_count);
    put_u16(c, stats_.schema_count);
    put_u32(c, stats_.channel_count);
    put_u32(c, stats_.attachment_count);
    put_u32(c, stats_.metadata_count);
    put_u32(c, stats_.chunk_count);
    put_u64(c, stats_.message_start_time);
    put_u64(c, stats_.message_end_time);
    put_u16_u64_map(c, stats_.channel_message_counts);
    emit_record(Opcode::kStatistics, c);
  });
  group(Opcode::kMetadataIndex, [&] {
    for (const MetadataIndex& m : metadata_indexes_) {
      c.clear();
      put_u64(c, m.offset);
      put_u64(c, m.length);
      put_string(c, m.name);
      emit_record(Opcode::kMetadataIndex, c);
    }
  });
  group(Opcode::kAttachmentIndex, [&] {
    for (const AttachmentIndex& a : attachment_indexes_) {
      c.clear();
      put_u64(c, a.offset);
      put_u64(c, a.length);
      put_u64(c, a.log_time);
      put_u64(c, a.create_time);
      put_u64(c, a.data_size);
      put_string(c, a.name);
      put_string(c, a.media_type);
      emit_record(Opcode::kAttachmentIndex, c);
    }
  });
  group(Opcode::kChunkIndex, [&] {
    for (const ChunkIndex& ci : chunk_indexes_) {
      c.clear();
      put_u64(c, ci.message_start_time);
      put_u64(c, ci.message_end_time);
      put_u64(c, ci.chunk_start_offset);
      put_u64(c, ci.chunk_length);
      put_u16_u64_map(c, ci.message_index_offsets);
      put_u64(c, ci.message_index_length);
      put_string(c, ci.compression);
      put_u64(c, ci.compressed_size);
      put_u64(c, ci.uncompressed_size);
      emit_record(Opcode::kChunkIndex, c);
    }
  });
  const std::uint64_t summary_offset_start = position_;
  for (const SummaryOffset& g : groups) {
    c.clear();
    put_u8(c, g.group_opcode);
    put_u64(c, g.group_start);
    put_u64(c, g.group_length);
    emit_record(Opcode::kSummaryOffset, c);
  }
  // Footer: the summary CRC covers everything from summary_start through
  // the footer's summary_offset_start field.
  c.clear();
  put_u8(c, static_cast<std::uint8_t>(Opcode::kFooter));
  put_u64(c, 8 + 8 + 4);
  put_u64(c, summary_start);
  put_u64(c, summary_offset_start);
  emit(c);
  emit_buffered();
  sink_->mode = CrcMode::kNone;
  c.clear();
  put_u32(c, summary_crc_);
  put_bytes(c, kMagic, sizeof kMagic);
  emit(c);
}

}  // namespace craned::record::mcap
