// The recorder: records of the real-time cycle to MCAP files, written by a
// thread of its own.
//
//   real-time thread                      recorder thread
//   ----------------                      ---------------
//   channel.push(t_ns, record)  --SPSC-->  pops every channel's queue in push
//   (copies a fixed-size,                  order, serialises each record to
//    trivially copyable T; never           JSON (its channel's write_json),
//    allocates, blocks or writes;          batches messages into chunks (size
//    a full queue drops the record         or time), writes the file, rotates
//    and counts it)                        it by size, deletes old files
//
// Use (the daemon registers its channels before the loop starts):
//
//   craned::record::RecorderOptions o;
//   o.folder = "/var/lib/craned/recordings";  o.max_file_bytes = 64 << 20;
//   o.max_files = 20;
//   craned::record::Recorder rec(o);
//   auto& cycle = rec.add_channel<CycleRecord, 64>({
//       "/craned/cycle", "craned.CycleRecord", kCycleSchemaJson,
//       [](const CycleRecord& r, JsonWriter& w) { w.begin_object(); ... w.end_object(); }});
//   rec.start();                       // first file, recorder thread
//   ... in the cycle:  cycle.push(now_ns, record);      // RT-safe
//   rec.stop();                        // drains, writes summary + footer
//
// Threads: RecordChannel::push (and dropped()/pushed()) from ONE producer
// thread per Recorder (the control cycle): all channels of a recorder share
// one push counter, which orders the file. Everything else from the thread
// that owns the Recorder; stats() from any thread except the real-time one
// (it takes a mutex).
//
// Each message: log_time = publish_time = the stamp given to push() (the
// loop clock's ns); sequence = the channel's push count, dropped pushes
// included, so a gap in a channel's sequence shows where records were lost.
// Messages appear in the file in push order across all channels.
//
// Files: `file` names one file (craned --record FILE.mcap, no rotation), or
// `folder` receives <prefix>_<YYYYMMDDTHHMMSS>Z_<NNNN>.mcap files (UTC wall
// clock at opening, NNNN counting from 0000, never reusing a name). Each
// file is a complete MCAP file (mcap.hpp) with all schemas and channels, the
// metadata record "craned.recording" (start_time_unix_ns, start_time_utc,
// file_index, previous_file, and RecorderOptions::metadata) and every
// RecorderOptions::attachments entry; at its close the metadata record
// "craned.recorder" (messages_written, messages_dropped and
// messages_dropped:<topic>, counted since start()). A file is rotated once it
// reaches max_file_bytes (after the chunk that crossed it, so it may exceed it
// by one chunk plus the summary). Whenever a file is opened, the oldest files
// of the folder matching the pattern are deleted until at most max_files
// files and max_total_bytes bytes remain (the open file counts, and is never
// deleted). A crash loses at most the open chunk, i.e. the last
// chunk_interval or chunk_size_bytes of records: mcap::recover() reads the
// rest.
//
// A write error (disk full, ...) stops the recording: the error is kept in
// stats().error, the file is left as it is (recoverable), and later records
// are popped and counted as discarded, so the cycle never notices.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "craned/record/json_writer.hpp"
#include "craned/record/mcap.hpp"
#include "craned/rt/spsc_queue.hpp"

namespace craned::record {

/// One channel of a recording: what the integration registers per stream.
template <typename T>
struct ChannelSpec {
  ChannelSpec(std::string topic_, std::string schema_name_, std::string json_schema_,
              std::function<void(const T&, JsonWriter&)> write_json_,
              mcap::KeyValueMap metadata_ = {})
      : topic(std::move(topic_)),
        schema_name(std::move(schema_name_)),
        json_schema(std::move(json_schema_)),
        write_json(std::move(write_json_)),
        metadata(std::move(metadata_)) {}

  std::string topic;        ///< e.g. "/craned/cycle"; unique within a recorder
  std::string schema_name;  ///< e.g. "craned.CycleRecord", "foxglove.LaserScan"
  std::string json_schema;  ///< JSON Schema text (encoding "jsonschema")
  /// Writes one record as one JSON value (an object). Recorder thread only.
  std::function<void(const T&, JsonWriter&)> write_json;
  mcap::KeyValueMap metadata;  ///< the MCAP Channel record's metadata
};

struct AttachmentSpec {
  std::string name;        ///< e.g. "craned.yaml"
  std::string media_type;  ///< e.g. "application/yaml"
  std::string data;
};

struct RecorderOptions {
  std::filesystem::path file;         ///< one file, no rotation; or:
  std::filesystem::path folder;       ///< rotating files in this (existing) folder
  std::string prefix = "craned";      ///< folder: file name prefix ([A-Za-z0-9_-]+)
  std::uint64_t max_file_bytes = 0;   ///< folder: rotate at this size (0: never)
  std::uint32_t max_files = 0;        ///< folder: files kept (0: no limit)
  std::uint64_t max_total_bytes = 0;  ///< folder: bytes kept (0: no limit)
  mcap::Compression compression = mcap::Compression::kZstd;
  int zstd_level = 3;
  std::uint64_t chunk_size_bytes = 512 * 1024;  ///< uncompressed records per chunk
  /// A chunk is written at the latest this long after its first message
  /// (the most a crash loses).
  std::chrono::nanoseconds chunk_interval = std::chrono::seconds(1);
  std::chrono::milliseconds poll_interval{10};  ///< the thread's period
  bool sync_each_chunk = true;                  ///< fdatasync after every chunk
  mcap::KeyValueMap metadata;                   ///< added to "craned.recording"
  std::vector<AttachmentSpec> attachments;      ///< written into every file
  /// Wall clock (ns since the Unix epoch): file names, start_time_*.
  /// Default CLOCK_REALTIME.
  std::function<std::int64_t()> wall_clock_ns;
  /// Monotonic clock (ns) for chunk_interval. Default CLOCK_MONOTONIC.
  std::function<std::int64_t()> steady_clock_ns;
};

/// Throws std::invalid_argument naming the field and value, e.g.
/// "record.max_file_bytes = 1000: below chunk_size_bytes (524288)".
void validate(const RecorderOptions& options);

struct ChannelStats {
  std::string topic;
  std::uint64_t pushed = 0;        ///< push() calls (accepted + dropped + invalid)
  std::uint64_t dropped = 0;       ///< queue full
  std::uint64_t invalid_time = 0;  ///< negative log time (not recorded)
  std::uint64_t written = 0;       ///< messages written to a file
};

struct RecorderStats {
  std::uint64_t pushed = 0;
  std::uint64_t dropped = 0;
  std::uint64_t invalid_time = 0;
  std::uint64_t written = 0;
  std::uint64_t discarded = 0;  ///< popped after a write error
  std::uint64_t files_opened = 0;
  std::uint64_t files_deleted = 0;  ///< by retention
  std::uint64_t chunks = 0;         ///< written in all files
  std::filesystem::path current_file;
  std::string error;  ///< the write error that stopped the recording ("" if none)
  std::vector<ChannelStats> channels;
};

namespace detail {

/// The producer's push counter, shared by the channels of one recorder.
struct PushOrder {
  std::uint64_t next = 0;  ///< producer only
  alignas(64) std::atomic<std::uint64_t> published{0};
};

/// The recorder thread's view of a channel.
class ChannelBase {
 public:
  ChannelBase(std::string topic, std::string schema_name, std::string json_schema,
              mcap::KeyValueMap metadata, PushOrder* order)
      : topic_(std::move(topic)),
        schema_name_(std::move(schema_name)),
        json_schema_(std::move(json_schema)),
        metadata_(std::move(metadata)),
        order_(order) {}
  virtual ~ChannelBase() = default;
  ChannelBase(const ChannelBase&) = delete;
  ChannelBase& operator=(const ChannelBase&) = delete;

  const std::string& topic() const { return topic_; }
  const std::string& schema_name() const { return schema_name_; }
  const std::string& json_schema() const { return json_schema_; }
  const mcap::KeyValueMap& metadata() const { return metadata_; }

  std::uint64_t pushed() const noexcept { return pushed_.load(std::memory_order_relaxed); }
  std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t invalid_time() const noexcept {
    return invalid_time_.load(std::memory_order_relaxed);
  }

  // Recorder thread. The head is the next record of this channel, popped
  // from the queue and not yet written.
  virtual bool fill_head() = 0;  ///< true when a head is available
  virtual std::uint64_t head_order() const = 0;
  struct Written {
    std::int64_t log_time_ns;
    std::uint32_t sequence;
  };
  /// Serialises the head into `json` (cleared first) and drops it.
  virtual Written write_head(std::string& json) = 0;
  virtual void drop_head() = 0;

  std::uint16_t mcap_id = 0;  ///< in the current file (recorder thread)
  std::uint64_t written = 0;  ///< recorder thread

 protected:
  void count(std::atomic<std::uint64_t>& c) noexcept {
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  std::string topic_, schema_name_, json_schema_;
  mcap::KeyValueMap metadata_;
  PushOrder* order_;
  std::atomic<std::uint64_t> pushed_{0}, dropped_{0}, invalid_time_{0};
};

}  // namespace detail

/// A typed channel. push() is the real-time side.
template <typename T, std::size_t Capacity>
class RecordChannel final : public detail::ChannelBase {
  static_assert(std::is_trivially_copyable_v<T>, "records cross threads by copy");

 public:
  RecordChannel(ChannelSpec<T> spec, detail::PushOrder* order)
      : ChannelBase(std::move(spec.topic), std::move(spec.schema_name), std::move(spec.json_schema),
                    std::move(spec.metadata), order),
        write_json_(std::move(spec.write_json)) {}

  /// Real-time safe: copies `record` into the queue. False when the queue is
  /// full (the record is dropped and counted) or log_time_ns < 0 (counted as
  /// invalid_time). Never allocates, blocks, logs or writes a file.
  bool push(std::int64_t log_time_ns, const T& record) noexcept {
    const auto sequence = static_cast<std::uint32_t>(pushed_.load(std::memory_order_relaxed));
    count(pushed_);
    if (log_time_ns < 0) {
      count(invalid_time_);
      return false;
    }
    const std::uint64_t order = order_->next++;
    const bool ok = queue_.try_push(Slot{order, log_time_ns, sequence, record});
    if (!ok) count(dropped_);
    order_->published.store(order_->next, std::memory_order_release);
    return ok;
  }

  static constexpr std::size_t capacity() { return Capacity; }
  /// Producer side: no room for a push now (the consumer may make room at
  /// any moment). Real-time safe.
  bool full() const noexcept { return queue_.size() >= Capacity; }

  bool fill_head() override {
    if (has_head_) return true;
    has_head_ = queue_.try_pop(head_);
    return has_head_;
  }
  std::uint64_t head_order() const override { return head_.order; }
  Written write_head(std::string& json) override {
    json.clear();
    JsonWriter w(json);
    write_json_(head_.record, w);
    if (w.depth() != 0) {
      throw std::logic_error("write_json of channel " + topic_ + " left an object or array open");
    }
    has_head_ = false;
    return {head_.log_time_ns, head_.sequence};
  }
  void drop_head() override { has_head_ = false; }

 private:
  struct Slot {
    std::uint64_t order;
    std::int64_t log_time_ns;
    std::uint32_t sequence;
    T record;
  };
  std::function<void(const T&, JsonWriter&)> write_json_;
  rt::SpscQueue<Slot, Capacity> queue_;
  Slot head_{};
  bool has_head_ = false;
};

class Recorder {
 public:
  explicit Recorder(RecorderOptions options);  ///< validates (std::invalid_argument)
  ~Recorder();                                 ///< stop()
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Registers a channel, before open()/start(). The returned channel lives
  /// as long as the recorder. Throws std::invalid_argument for an empty or
  /// duplicate topic, an empty schema name or a missing write_json.
  template <typename T, std::size_t Capacity = 256>
  RecordChannel<T, Capacity>& add_channel(ChannelSpec<T> spec) {
    check_new_channel(spec.topic, spec.schema_name, static_cast<bool>(spec.write_json));
    auto channel = std::make_unique<RecordChannel<T, Capacity>>(std::move(spec), &order_);
    auto& ref = *channel;
    channels_.push_back(std::move(channel));
    return ref;
  }

  /// open() and the recorder thread.
  void start();
  /// Stops the thread, writes what is queued, closes the file. Idempotent.
  /// Call it once the producer has stopped pushing.
  void stop();

  // Without the thread (tests, tools): the recorder thread runs these.
  /// Creates the first file (throws mcap::McapError / std::invalid_argument).
  void open();
  /// Writes what the channels hold, flushes a chunk that is older than
  /// chunk_interval, rotates the file. Write errors are kept, not thrown.
  void service();
  /// service(), then the summary and footer of the current file.
  void close();

  RecorderStats stats() const;  ///< any thread but the real-time one

 private:
  void check_new_channel(const std::string& topic, const std::string& schema_name,
                         bool has_writer) const;
  void open_file();
  void close_file();
  void rotate_if_full();
  void apply_retention();
  void fail(const std::string& error);
  std::int64_t steady_now() const;

  RecorderOptions options_;
  detail::PushOrder order_;
  std::vector<std::unique_ptr<detail::ChannelBase>> channels_;

  // Recorder thread.
  std::unique_ptr<mcap::McapWriter> writer_;
  std::string json_;
  std::int64_t chunk_opened_ns_ = 0;
  std::uint64_t file_index_ = 0;
  std::uint64_t name_counter_ = 0;
  std::uint64_t chunks_before_ = 0;  // chunks of the files already closed
  std::filesystem::path previous_file_;
  bool opened_ = false;
  bool closed_ = false;
  bool failed_ = false;

  mutable std::mutex mutex_;  // guards stats_ (never taken by the RT thread)
  RecorderStats stats_;

  std::thread thread_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
};

}  // namespace craned::record
