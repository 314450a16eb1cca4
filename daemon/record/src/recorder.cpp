#include "craned/record/recorder.hpp"

#include <time.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <set>
#include <system_error>

namespace craned::record {

namespace fs = std::filesystem;

namespace {

std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// "20250102T030405Z" (name) or "2025-01-02T03:04:05.123456789Z" (iso).
std::string utc(std::int64_t unix_ns, bool iso) {
  std::int64_t sec = unix_ns / 1'000'000'000;
  std::int64_t nsec = unix_ns % 1'000'000'000;
  if (nsec < 0) {
    nsec += 1'000'000'000;
    --sec;
  }
  const auto t = static_cast<time_t>(sec);
  tm parts{};
  gmtime_r(&t, &parts);
  char buf[48];
  if (iso) {
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%09lldZ", parts.tm_year + 1900,
                  parts.tm_mon + 1, parts.tm_mday, parts.tm_hour, parts.tm_min, parts.tm_sec,
                  static_cast<long long>(nsec));
  } else {
    std::snprintf(buf, sizeof buf, "%04d%02d%02dT%02d%02d%02dZ", parts.tm_year + 1900,
                  parts.tm_mon + 1, parts.tm_mday, parts.tm_hour, parts.tm_min, parts.tm_sec);
  }
  return buf;
}

bool all_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

/// <prefix>_<YYYYMMDDTHHMMSS>Z_<NNNN>.mcap
bool is_recording_name(const std::string& name, const std::string& prefix) {
  const std::string_view n(name);
  const std::string head = prefix + "_";
  if (n.size() < head.size() + 16 + 1 + 4 + 5 || n.substr(0, head.size()) != head) return false;
  if (n.substr(n.size() - 5) != ".mcap") return false;
  const std::string_view stamp = n.substr(head.size(), 16);
  if (!all_digits(stamp.substr(0, 8)) || stamp[8] != 'T' || !all_digits(stamp.substr(9, 6)) ||
      stamp[15] != 'Z') {
    return false;
  }
  const std::string_view rest = n.substr(head.size() + 16);
  return rest.size() >= 1 + 4 + 5 && rest[0] == '_' &&
         all_digits(rest.substr(1, rest.size() - 1 - 5));
}

const std::set<std::string>& reserved_metadata_keys() {
  static const std::set<std::string> keys{"start_time_unix_ns", "start_time_utc", "file_index",
                                          "previous_file"};
  return keys;
}

}  // namespace

void validate(const RecorderOptions& o) {
  auto bad = [](const std::string& m) { throw std::invalid_argument("record." + m); };
  if (o.file.empty() == o.folder.empty()) {
    bad(std::string("file / folder: give exactly one (file = \"") + o.file.string() +
        "\", folder = \"" + o.folder.string() + "\")");
  }
  if (!o.file.empty()) {
    if (o.max_file_bytes != 0 || o.max_files != 0 || o.max_total_bytes != 0) {
      bad("file = \"" + o.file.string() +
          "\": rotation and retention (max_file_bytes, max_files, max_total_bytes) need a folder");
    }
  } else {
    std::error_code ec;
    if (!fs::is_directory(o.folder, ec)) {
      bad("folder = \"" + o.folder.string() + "\": not an existing directory");
    }
    if (o.prefix.empty() || !std::all_of(o.prefix.begin(), o.prefix.end(), [](char c) {
          return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '-';
        })) {
      bad("prefix = \"" + o.prefix + "\": must be non-empty letters, digits, '_' or '-'");
    }
  }
  constexpr std::uint64_t kMaxChunk = std::uint64_t{64} << 20;
  if (o.chunk_size_bytes < 1024 || o.chunk_size_bytes > kMaxChunk) {
    bad("chunk_size_bytes = " + std::to_string(o.chunk_size_bytes) + ": outside [1024, " +
        std::to_string(kMaxChunk) + "]");
  }
  if (o.max_file_bytes != 0 && o.max_file_bytes < o.chunk_size_bytes) {
    bad("max_file_bytes = " + std::to_string(o.max_file_bytes) + ": below chunk_size_bytes (" +
        std::to_string(o.chunk_size_bytes) + ")");
  }
  if (o.max_total_bytes != 0 && o.max_file_bytes != 0 && o.max_total_bytes < o.max_file_bytes) {
    bad("max_total_bytes = " + std::to_string(o.max_total_bytes) + ": below max_file_bytes (" +
        std::to_string(o.max_file_bytes) + "), no closed file could be kept");
  }
  if (o.zstd_level < 1 || o.zstd_level > 19) {
    bad("zstd_level = " + std::to_string(o.zstd_level) + ": outside [1, 19]");
  }
  if (o.chunk_interval.count() <= 0) {
    bad("chunk_interval = " + std::to_string(o.chunk_interval.count()) + " ns: must be positive");
  }
  if (o.poll_interval.count() <= 0) {
    bad("poll_interval = " + std::to_string(o.poll_interval.count()) + " ms: must be positive");
  }
  for (const auto& [k, v] : o.metadata) {
    if (reserved_metadata_keys().count(k) != 0) {
      bad("metadata." + k + ": the recorder writes this key itself");
    }
  }
  for (const AttachmentSpec& a : o.attachments) {
    if (a.name.empty()) bad("attachments: an attachment without a name");
  }
  if (o.attachment_zstd_level < 1 || o.attachment_zstd_level > 19) {
    bad("attachment_zstd_level = " + std::to_string(o.attachment_zstd_level) + ": outside [1, 19]");
  }
}

Recorder::Recorder(RecorderOptions options) : options_(std::move(options)) {
  validate(options_);
  if (!options_.wall_clock_ns) options_.wall_clock_ns = [] { return clock_ns(CLOCK_REALTIME); };
  if (!options_.steady_clock_ns) {
    options_.steady_clock_ns = [] { return clock_ns(CLOCK_MONOTONIC); };
  }
  for (const AttachmentSpec& a : options_.attachments) {
    if (a.compress) {
      stored_attachments_.push_back(compress_attachment(a.name, a.media_type, a.data,
                                                        options_.attachment_zstd_level, a.sha256));
    } else {
      stored_attachments_.push_back({a.name, a.media_type, a.data, {}});
    }
  }
}

Recorder::~Recorder() {
  try {
    stop();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw
  }
}

void Recorder::check_new_channel(const std::string& topic, const std::string& schema_name,
                                 bool has_writer) const {
  if (opened_) throw std::invalid_argument("Recorder::add_channel(" + topic + "): after open()");
  if (topic.empty()) throw std::invalid_argument("Recorder::add_channel: empty topic");
  if (schema_name.empty()) {
    throw std::invalid_argument("Recorder::add_channel(" + topic + "): empty schema name");
  }
  if (!has_writer) {
    throw std::invalid_argument("Recorder::add_channel(" + topic + "): no write_json");
  }
  for (const auto& ch : channels_) {
    if (ch->topic() == topic) {
      throw std::invalid_argument("Recorder::add_channel(" + topic + "): duplicate topic");
    }
  }
  if (channels_.size() >= 0xFFFF) throw std::invalid_argument("Recorder: too many channels");
}

std::int64_t Recorder::steady_now() const {
  return options_.steady_clock_ns();
}

void Recorder::start() {
  open();
  stopping_ = false;
  thread_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(wake_mutex_);
    while (!stopping_) {
      lock.unlock();
      service();
      lock.lock();
      wake_.wait_for(lock, options_.poll_interval, [this] { return stopping_; });
    }
  });
}

void Recorder::stop() {
  {
    std::lock_guard<std::mutex> lock(wake_mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  close();
}

void Recorder::open() {
  if (opened_) throw std::invalid_argument("Recorder::open: already open");
  open_file();
  opened_ = true;
}

void Recorder::open_file() {
  const std::int64_t wall = options_.wall_clock_ns();
  fs::path path = options_.file;
  const bool rotating = !options_.folder.empty();
  if (rotating) {
    const std::string stamp = utc(wall, false);
    for (;;) {
      char counter[24];
      std::snprintf(counter, sizeof counter, "%04llu",
                    static_cast<unsigned long long>(name_counter_++));
      path = options_.folder / (options_.prefix + "_" + stamp + "_" + counter + ".mcap");
      std::error_code ec;
      if (!fs::exists(path, ec)) break;
    }
  }
  mcap::WriterOptions wo;
  wo.compression = options_.compression;
  wo.zstd_level = options_.zstd_level;
  wo.chunk_size_bytes = options_.chunk_size_bytes;
  wo.sync_each_chunk = options_.sync_each_chunk;
  auto writer = std::make_unique<mcap::McapWriter>(wo);
  writer->open(path, rotating);
  for (auto& ch : channels_) {
    const std::uint16_t schema =
        writer->add_schema(ch->schema_name(), "jsonschema", ch->json_schema());
    ch->mcap_id = writer->add_channel(schema, ch->topic(), "json", ch->metadata());
  }
  mcap::KeyValueMap meta = options_.metadata;
  meta["start_time_unix_ns"] = std::to_string(wall);
  meta["start_time_utc"] = utc(wall, true);
  meta["file_index"] = std::to_string(file_index_);
  meta["previous_file"] = previous_file_.string();
  writer->write_metadata("craned.recording", meta);
  for (const StoredAttachment& a : stored_attachments_) {
    if (!a.metadata.empty()) writer->write_metadata(kAttachmentMetadataName, a.metadata);
    writer->write_attachment(
        a.name, a.media_type, 0, static_cast<std::uint64_t>(std::max<std::int64_t>(wall, 0)),
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(a.data.data()),
                                      a.data.size()));
  }
  writer_ = std::move(writer);
  ++file_index_;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.files_opened;
    stats_.current_file = path;
  }
  if (rotating) apply_retention();
}

void Recorder::close_file() {
  if (!writer_) return;
  mcap::KeyValueMap meta;
  std::uint64_t written = 0, dropped = 0;
  for (const auto& ch : channels_) {
    written += ch->written;
    dropped += ch->dropped();
    meta["messages_dropped:" + ch->topic()] = std::to_string(ch->dropped());
  }
  meta["messages_written"] = std::to_string(written);
  meta["messages_dropped"] = std::to_string(dropped);
  writer_->write_metadata("craned.recorder", meta);
  writer_->close();
  chunks_before_ += writer_->statistics().chunk_count;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    previous_file_ = stats_.current_file.filename();
  }
  writer_.reset();
}

void Recorder::rotate_if_full() {
  if (options_.folder.empty() || options_.max_file_bytes == 0) return;
  if (writer_->file_bytes() < options_.max_file_bytes) return;
  close_file();
  open_file();
}

void Recorder::apply_retention() {
  struct Entry {
    std::string name;
    std::uint64_t bytes;
  };
  std::vector<Entry> closed;
  std::uint64_t total = 0;
  const std::string current = stats().current_file.filename().string();
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(options_.folder, ec)) {
    const std::string name = e.path().filename().string();
    if (!is_recording_name(name, options_.prefix)) continue;
    std::error_code size_ec;
    const auto bytes = e.is_regular_file(size_ec) ? e.file_size(size_ec) : 0;
    if (size_ec) continue;
    total += bytes;
    if (name != current) closed.push_back({name, bytes});
  }
  std::sort(closed.begin(), closed.end(),
            [](const Entry& a, const Entry& b) { return a.name < b.name; });
  std::size_t count = closed.size() + 1;
  std::uint64_t deleted = 0;
  for (const Entry& e : closed) {
    const bool too_many = options_.max_files != 0 && count > options_.max_files;
    const bool too_big = options_.max_total_bytes != 0 && total > options_.max_total_bytes;
    if (!too_many && !too_big) break;
    std::error_code rm_ec;
    fs::remove(options_.folder / e.name, rm_ec);
    if (rm_ec) continue;  // kept; counted again at the next rotation
    --count;
    total -= e.bytes;
    ++deleted;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.files_deleted += deleted;
}

void Recorder::fail(const std::string& error) {
  failed_ = true;
  if (writer_) writer_->abandon();
  writer_.reset();
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.error = error;
  stats_.current_file.clear();
}

void Recorder::service() {
  if (!opened_ || closed_) return;
  const std::int64_t now = steady_now();
  const std::uint64_t limit = order_.published.load(std::memory_order_acquire);
  std::uint64_t discarded = 0;
  for (;;) {
    // The channel whose next record was pushed first (below the limit: every
    // record pushed before it is in its queue, so the order is exact).
    detail::ChannelBase* next = nullptr;
    for (auto& ch : channels_) {
      if (!ch->fill_head() || ch->head_order() >= limit) continue;
      if (next == nullptr || ch->head_order() < next->head_order()) next = ch.get();
    }
    if (next == nullptr) break;
    if (failed_) {
      next->drop_head();
      ++discarded;
      continue;
    }
    bool handed = false;  // to the writer (counted as written)
    try {
      const auto w = next->write_head(json_);
      if (writer_->open_chunk_messages() == 0) chunk_opened_ns_ = now;
      const auto t = static_cast<std::uint64_t>(w.log_time_ns);
      ++next->written;
      handed = true;
      writer_->write_message(next->mcap_id, w.sequence, t, t, json_);
      if (writer_->open_chunk_messages() == 0) rotate_if_full();  // the message closed a chunk
    } catch (const std::exception& e) {
      if (!handed) {
        next->drop_head();
        ++discarded;
      }
      fail(e.what());
    }
  }
  if (!failed_ && writer_->open_chunk_messages() > 0 &&
      now - chunk_opened_ns_ >= options_.chunk_interval.count()) {
    try {
      writer_->flush_chunk();
      rotate_if_full();
    } catch (const std::exception& e) {
      fail(e.what());
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.discarded += discarded;
  stats_.written = 0;
  stats_.channels.resize(channels_.size());
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    stats_.channels[i].written = channels_[i]->written;
    stats_.written += channels_[i]->written;
  }
  stats_.chunks = chunks_before_ + (writer_ ? writer_->statistics().chunk_count : 0);
}

void Recorder::close() {
  if (!opened_ || closed_) return;
  service();
  if (!failed_) {
    try {
      close_file();
    } catch (const std::exception& e) {
      fail(e.what());
    }
  }
  closed_ = true;
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.chunks = chunks_before_;
}

RecorderStats Recorder::stats() const {
  RecorderStats s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s = stats_;
  }
  s.channels.resize(channels_.size());
  s.pushed = s.dropped = s.invalid_time = 0;
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    ChannelStats& c = s.channels[i];
    c.topic = channels_[i]->topic();
    c.pushed = channels_[i]->pushed();
    c.dropped = channels_[i]->dropped();
    c.invalid_time = channels_[i]->invalid_time();
    s.pushed += c.pushed;
    s.dropped += c.dropped;
    s.invalid_time += c.invalid_time;
  }
  return s;
}

}  // namespace craned::record
