#include "craned/recording/daemon_recorder.hpp"

#include <sched.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "craned/drivers/replay/recorded_samples.hpp"
#include "craned/record/schema.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/version/version.hpp"

#ifndef CRANED_BUILD_TYPE
#define CRANED_BUILD_TYPE "unknown"
#endif
#ifndef CRANED_COMPILER
#define CRANED_COMPILER "unknown"
#endif

namespace craned::recording {

namespace rp = drivers::replay;
using daemon::CycleRecord;
using daemon::TimeNs;
using record::JsonField;
using record::JsonType;
using record::JsonWriter;

namespace {

/// start: the loop's epoch (t_s = 0); shutdown: the cycle that saw the request.
struct LoopMark {
  enum class Kind : std::uint8_t { kStart, kShutdown };
  Kind kind = Kind::kStart;
  std::int64_t epoch_ns = 0;
  std::int64_t period_ns = 0;
};

std::string read_text(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(std::string(what) + " " + path + ": cannot be read");
  std::stringstream b;
  b << in.rdbuf();
  return b.str();
}

template <typename Ch, typename T>
void put(Ch* ch, bool wait, TimeNs t, const T& v) {
  if (ch == nullptr) return;
  if (wait) {
    while (ch->full()) sched_yield();  // simulated time only (RecordingSetup::backpressure)
  }
  ch->push(t, v);
}

void write_command(const dds::CommandRecord& c, JsonWriter& w) {
  char sender[sizeof c.sender + 1] = {};
  for (std::size_t i = 0; i < sizeof c.sender && c.sender[i] != '\0'; ++i) sender[i] = c.sender[i];
  w.begin_object()
      .field("received_ns", static_cast<std::uint64_t>(c.received_ns))
      .field("sequence", static_cast<std::uint64_t>(c.sequence))
      .field("kind", dds::to_string(c.kind))
      .field("kind_code", static_cast<std::uint64_t>(c.kind))
      .field("target_m", c.target_m)
      .field("sender", std::string_view(sender))
      .field("authenticated", c.authenticated)
      .end_object();
}

template <std::size_t N>
std::string_view text_of(const char (&s)[N]) {
  std::size_t n = 0;
  while (n < N && s[n] != '\0') ++n;
  return {s, n};
}

void write_event(const dds::EventRecord& e, JsonWriter& w) {
  w.begin_object()
      .field("stamp_ns", static_cast<std::uint64_t>(e.stamp_ns))
      .field("kind", dds::to_string(e.kind))
      .field("mode_from", dds::to_string(e.mode_from))
      .field("mode_to", dds::to_string(e.mode_to))
      .field("x_m", e.x_m)
      .field("v_mps", e.v_mps)
      .field("theta_rad", e.theta_rad)
      .field("theta_dot_radps", e.theta_dot_radps)
      .field("value", e.value)
      .field("command_sequence", static_cast<std::uint64_t>(e.command_sequence))
      .field("command_sender", text_of(e.command_sender))
      .field("reason", text_of(e.reason))
      .field("obstacle_present", e.obstacle_present)
      .field("obstacle_distance_m", e.obstacle_distance_m)
      .field("zone_length_m", e.zone_length_m)
      .end_object();
}

void write_loop_mark(const LoopMark& m, JsonWriter& w) {
  w.begin_object()
      .field("kind", m.kind == LoopMark::Kind::kStart ? "start" : "shutdown")
      .field("epoch_ns", m.epoch_ns)
      .field("period_ns", m.period_ns)
      .end_object();
}

void write_margin(const daemon::MarginUpdate& u, JsonWriter& w) {
  w.begin_object()
      .field("region", u.region)
      .field("margin_m", u.margin_m)
      .field("stop_time_margin_s", u.stop_time_margin_s)
      .field("reset_generation", static_cast<std::uint64_t>(u.reset_generation))
      .end_object();
}

std::string schema_of(const char* title, std::vector<JsonField> fields, const char* what) {
  return record::json_object_schema(title, fields, what);
}

// ---- the decorators ---------------------------------------------------------

class RecordingSwingSensor final : public drivers::SwingAngleSensor {
 public:
  RecordingSwingSensor(drivers::DriverPtr<drivers::SwingAngleSensor> inner,
                       record::RecordChannel<drivers::SwingSample, 256>& ch, bool wait)
      : inner_(std::move(inner)), ch_(ch), wait_(wait) {}
  void configure(const drivers::DriverParameters& p) override { inner_->configure(p); }
  drivers::Result activate(TimeNs now) override { return inner_->activate(now); }
  void deactivate(TimeNs now) override { inner_->deactivate(now); }
  drivers::SwingSample read(TimeNs now) override {
    const drivers::SwingSample s = inner_->read(now);
    put(&ch_, wait_, now, s);
    return s;
  }

 private:
  drivers::DriverPtr<drivers::SwingAngleSensor> inner_;
  record::RecordChannel<drivers::SwingSample, 256>& ch_;
  bool wait_;
};

class RecordingRangeScanner final : public drivers::RangeScanner {
 public:
  RecordingRangeScanner(drivers::DriverPtr<drivers::RangeScanner> inner,
                        record::RecordChannel<rp::ScanSample, 32>& ch,
                        const drivers::ScannerMount& mount, bool wait)
      : inner_(std::move(inner)), ch_(ch), wait_(wait) {
    sample_.mount = mount;
  }
  void configure(const drivers::DriverParameters& p) override { inner_->configure(p); }
  drivers::Result activate(TimeNs now) override { return inner_->activate(now); }
  void deactivate(TimeNs now) override { inner_->deactivate(now); }
  bool read(TimeNs now, drivers::RangeScan& out) override {
    const bool have = inner_->read(now, out);
    // Each scan once: the first, then every new sequence (a replay gives the
    // newest recorded one, as the driver did).
    if (have && (!recorded_any_ || out.header.sequence != last_sequence_)) {
      recorded_any_ = true;
      last_sequence_ = out.header.sequence;
      sample_.scan = out;
      put(&ch_, wait_, now, sample_);
    }
    return have;
  }

 private:
  drivers::DriverPtr<drivers::RangeScanner> inner_;
  record::RecordChannel<rp::ScanSample, 32>& ch_;
  bool wait_;
  bool recorded_any_ = false;
  std::uint32_t last_sequence_ = 0;
  rp::ScanSample sample_;  // the record (kept here: 6 KB is too much for the stack each cycle)
};

class RecordingTrolleyDrive final : public drivers::TrolleyDrive {
 public:
  using Kind = rp::DriveCommand::Kind;
  RecordingTrolleyDrive(drivers::DriverPtr<drivers::TrolleyDrive> inner,
                        record::RecordChannel<drivers::DriveFeedback, 256>& feedback,
                        record::RecordChannel<rp::DriveCommand, 256>& commands, bool wait)
      : inner_(std::move(inner)), feedback_(feedback), commands_(commands), wait_(wait) {}
  void configure(const drivers::DriverParameters& p) override { inner_->configure(p); }
  drivers::Result activate(TimeNs now) override {
    put(&commands_, wait_, now, rp::DriveCommand{Kind::kActivate, 0.0});
    return inner_->activate(now);
  }
  void deactivate(TimeNs now) override {
    put(&commands_, wait_, now, rp::DriveCommand{Kind::kDeactivate, 0.0});
    inner_->deactivate(now);
  }
  void enable(TimeNs now) override {
    put(&commands_, wait_, now, rp::DriveCommand{Kind::kEnable, 0.0});
    inner_->enable(now);
  }
  void disable(TimeNs now) override {
    put(&commands_, wait_, now, rp::DriveCommand{Kind::kDisable, 0.0});
    inner_->disable(now);
  }
  void quick_stop(TimeNs now) override {
    put(&commands_, wait_, now, rp::DriveCommand{Kind::kQuickStop, 0.0});
    inner_->quick_stop(now);
  }
  void fault_reset(TimeNs now) override {
    put(&commands_, wait_, now, rp::DriveCommand{Kind::kFaultReset, 0.0});
    inner_->fault_reset(now);
  }
  void command_force(TimeNs now, double force_n) override {
    put(&commands_, wait_, now, rp::DriveCommand{Kind::kForce, force_n});
    inner_->command_force(now, force_n);
  }
  void command_velocity(TimeNs now, double velocity_mps) override {
    put(&commands_, wait_, now, rp::DriveCommand{Kind::kVelocity, velocity_mps});
    inner_->command_velocity(now, velocity_mps);
  }
  drivers::DriveFeedback read(TimeNs now) override {
    const drivers::DriveFeedback f = inner_->read(now);
    put(&feedback_, wait_, now, f);
    return f;
  }

 private:
  drivers::DriverPtr<drivers::TrolleyDrive> inner_;
  record::RecordChannel<drivers::DriveFeedback, 256>& feedback_;
  record::RecordChannel<rp::DriveCommand, 256>& commands_;
  bool wait_;
};

}  // namespace

struct DaemonRecorder::Channels {
  record::RecordChannel<drivers::SwingSample, 256>* swing = nullptr;
  std::vector<record::RecordChannel<rp::ScanSample, 32>*> scans;
  record::RecordChannel<drivers::DriveFeedback, 256>* feedback = nullptr;
  record::RecordChannel<rp::DriveCommand, 256>* drive_commands = nullptr;
  record::RecordChannel<dds::CommandRecord, 64>* commands = nullptr;
  record::RecordChannel<dds::EventRecord, 256>* events = nullptr;
  record::RecordChannel<CycleRecord, 256>* cycles = nullptr;
  record::RecordChannel<LoopMark, 16>* loop = nullptr;
  record::RecordChannel<daemon::MarginUpdate, 16>* margins = nullptr;
};

void write_cycle_json(const CycleRecord& r, JsonWriter& w) {
  w.begin_object();
  records::for_each_field(r, [&w](const records::FieldInfo& info, const auto& value, bool) {
    using V = std::decay_t<decltype(value)>;
    if constexpr (std::is_same_v<V, bool>) {
      w.field(info.name, value);
    } else if constexpr (std::is_same_v<V, double>) {
      w.field(info.name, value);
    } else if constexpr (std::is_same_v<V, safety::Mode>) {
      w.field(info.name, safety::to_string(value));
    } else {
      w.field(info.name, static_cast<std::uint64_t>(value));
    }
  });
  w.end_object();
}

const std::string& cycle_json_schema() {
  static const std::string s = [] {
    std::vector<JsonField> fields;
    for (const records::FieldInfo& f : records::kCycleFields) {
      JsonType t = JsonType::kNumber;
      switch (f.type) {
        case records::FieldType::kUInt64:
        case records::FieldType::kUInt32:
          t = JsonType::kInteger;
          break;
        case records::FieldType::kDouble:
          t = JsonType::kNumber;
          break;
        case records::FieldType::kBool:
          t = JsonType::kBoolean;
          break;
        case records::FieldType::kMode:
          t = JsonType::kString;
          break;
      }
      std::string d = f.description;
      if (f.unit[0] != '\0') d += " [" + std::string(f.unit) + "]";
      if (f.valid_if != nullptr) d += " (meaningful when " + std::string(f.valid_if) + ")";
      fields.push_back({f.name, t, d});
    }
    return record::json_object_schema(
        "craned.CycleRecord", fields,
        "One control cycle: every field of the cycle record's table (daemon/records)");
  }();
  return s;
}

dds::CommandRecord read_command_json(const std::string& json) {
  const nlohmann::json j = nlohmann::json::parse(json);
  dds::CommandRecord c;
  c.received_ns = rp::json_u64(j, "received_ns");
  const std::uint64_t seq = rp::json_u64(j, "sequence");
  if (seq > 0xffffffffu) throw std::runtime_error("field sequence: beyond 32 bits");
  c.sequence = static_cast<std::uint32_t>(seq);
  const std::uint64_t kind = rp::json_u64(j, "kind_code");
  if (kind > static_cast<std::uint64_t>(dds::CommandKind::kHome)) {
    throw std::runtime_error("field kind_code: " + std::to_string(kind) + " is no command kind");
  }
  c.kind = static_cast<dds::CommandKind>(kind);
  c.target_m = rp::json_double(j, "target_m");
  const auto it = j.find("sender");
  if (it == j.end() || !it->is_string()) throw std::runtime_error("field sender: missing");
  const std::string sender = it->get<std::string>();
  if (sender.size() >= sizeof c.sender) throw std::runtime_error("field sender: too long");
  for (std::size_t i = 0; i < sender.size(); ++i) c.sender[i] = sender[i];
  c.authenticated = rp::json_bool(j, "authenticated");
  return c;
}

std::string recording_stats_json(const RecordingStats& s) {
  nlohmann::ordered_json j;
  j["file"] = s.current_file;
  j["messages_written"] = s.written;
  j["messages_dropped"] = s.dropped;
  nlohmann::ordered_json by = nlohmann::ordered_json::object();
  for (const auto& [topic, n] : s.dropped_by_topic) by[topic] = n;
  j["dropped_by_topic"] = by;
  j["files"] = s.files;
  j["chunks"] = s.chunks;
  j["error"] = s.error.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(s.error);
  return j.dump();
}

record::RecorderOptions recorder_options(const daemon::DaemonConfig& config,
                                         const RecordingSetup& setup) {
  record::RecorderOptions o;
  if (!setup.file.empty()) {
    o.file = setup.file;
    o.compression =
        config.record.zstd ? record::mcap::Compression::kZstd : record::mcap::Compression::kNone;
  } else {
    std::error_code ec;
    std::filesystem::create_directories(config.record.folder, ec);
    if (ec) {
      throw std::runtime_error("record.folder " + config.record.folder +
                               ": cannot be created: " + ec.message());
    }
    o.folder = config.record.folder;
    o.max_file_bytes = config.record.max_file_bytes;
    o.max_files = config.record.max_files;
    o.max_total_bytes = config.record.max_total_bytes;
    o.compression =
        config.record.zstd ? record::mcap::Compression::kZstd : record::mcap::Compression::kNone;
  }
  if (setup.backpressure) o.poll_interval = std::chrono::milliseconds(1);
  const std::string crane_text = read_text(config.crane_file, "crane_config");
  const std::string model_text = read_text(config.safety.safe_distance.file, "safe_distance.file");
  using safety::sha256_hex;
  o.metadata["craned_version"] = version::version_line("craned");
  o.metadata["git_describe"] = version::git_describe();
  o.metadata["package_version"] = version::package_version();
  o.metadata["build_type"] = CRANED_BUILD_TYPE;
  o.metadata["compiler"] = CRANED_COMPILER;
  o.metadata["clock"] = setup.clock;
  o.metadata["config_file"] = config.file;
  o.metadata["config_sha256"] = sha256_hex(config.text);
  o.metadata["crane_config_file"] = config.crane_file;
  o.metadata["crane_config_sha256"] = sha256_hex(crane_text);
  o.metadata["model_file"] = config.safety.safe_distance.file;
  o.metadata["model_sha256"] = sha256_hex(model_text);
  o.metadata["loop_period_s"] = std::to_string(config.loop.period_s);
  o.metadata["crane_id"] = config.dds.crane_id;
  std::string names;
  for (const daemon::DriverSpec& d : config.drivers.range_scanners) {
    names += (names.empty() ? "" : ",") + d.name;
  }
  o.metadata["scanners"] = names;
  for (const auto& [k, v] : setup.extra_metadata) o.metadata[k] = v;
  // The learned model (4.8 MB of YAML) is stored compressed: a recording
  // stays small and self-contained; the small texts stay readable as they are.
  for (const auto& [name, text] :
       {std::pair<const char*, const std::string&>{kConfigAttachment, config.text},
        {kCraneAttachment, crane_text},
        {kModelAttachment, model_text}}) {
    record::AttachmentSpec a{name, "application/yaml", text};
    a.compress = text.size() > setup.compress_attachments_over_bytes;
    a.sha256 = sha256_hex(text);
    o.attachments.push_back(std::move(a));
  }
  o.attachment_zstd_level = setup.attachment_zstd_level;
  if (setup.chunk_zstd_level != 0) o.zstd_level = setup.chunk_zstd_level;
  return o;
}

DaemonRecorder::DaemonRecorder(const daemon::DaemonConfig& config, const RecordingSetup& setup)
    : config_(config), setup_(setup), channels_(std::make_unique<Channels>()) {
  recorder_ = std::make_unique<record::Recorder>(recorder_options(config, setup));
  Channels& c = *channels_;
  c.swing = &recorder_->add_channel<drivers::SwingSample, 256>(
      {std::string(rp::kSwingTopic), rp::kSwingSchemaName, rp::swing_json_schema(),
       [](const drivers::SwingSample& s, JsonWriter& w) { rp::write_json(s, w); }});
  for (const daemon::DriverSpec& d : config.drivers.range_scanners) {
    c.scans.push_back(&recorder_->add_channel<rp::ScanSample, 32>(
        {rp::scan_topic(d.name),
         std::string(record::kLaserScanSchemaName),
         rp::scan_json_schema(),
         [](const rp::ScanSample& s, JsonWriter& w) { rp::write_json(s, w); },
         {{"scanner", d.name}}}));
  }
  c.feedback = &recorder_->add_channel<drivers::DriveFeedback, 256>(
      {std::string(rp::kDriveFeedbackTopic), rp::kDriveFeedbackSchemaName,
       rp::drive_feedback_json_schema(),
       [](const drivers::DriveFeedback& f, JsonWriter& w) { rp::write_json(f, w); }});
  c.drive_commands = &recorder_->add_channel<rp::DriveCommand, 256>(
      {std::string(rp::kDriveCommandTopic), rp::kDriveCommandSchemaName,
       rp::drive_command_json_schema(),
       [](const rp::DriveCommand& d, JsonWriter& w) { rp::write_json(d, w); }});
  c.commands = &recorder_->add_channel<dds::CommandRecord, 64>(
      {kDdsCommandTopic, "craned.Command",
       schema_of("craned.Command",
                 {{"received_ns", JsonType::kInteger, "when the DDS reader took it, ns"},
                  {"sequence", JsonType::kInteger, "the sender's sequence number"},
                  {"kind", JsonType::kString, "GOTO, STOP, RESUME, ESTOP, RESET, ..."},
                  {"kind_code", JsonType::kInteger, "dds::CommandKind"},
                  {"target_m", JsonType::kNumber, "GOTO: the target, m"},
                  {"sender", JsonType::kString, "the sender (its partition's name)"},
                  {"authenticated", JsonType::kBoolean, "DDS Security was on"}},
                 "A DDS command as the loop took it (its verdict is an event)"),
       write_command});
  c.events = &recorder_->add_channel<dds::EventRecord, 256>(
      {kEventTopic, "craned.Event",
       schema_of("craned.Event",
                 {{"stamp_ns", JsonType::kInteger, "loop clock, ns"},
                  {"kind", JsonType::kString, "the event kind (craned.idl's EventKind)"},
                  {"mode_from", JsonType::kString, ""},
                  {"mode_to", JsonType::kString, ""},
                  {"x_m", JsonType::kNumber, ""},
                  {"v_mps", JsonType::kNumber, ""},
                  {"theta_rad", JsonType::kNumber, ""},
                  {"theta_dot_radps", JsonType::kNumber, ""},
                  {"value", JsonType::kNumber, "kind-dependent"},
                  {"command_sequence", JsonType::kInteger, "a verdict: its command"},
                  {"command_sender", JsonType::kString, "a verdict: its sender"},
                  {"reason", JsonType::kString, ""},
                  {"obstacle_present", JsonType::kBoolean, ""},
                  {"obstacle_distance_m", JsonType::kNumber, ""},
                  {"zone_length_m", JsonType::kNumber, ""}},
                 "An event of the control loop (mode change, brake decision, fault, verdict)"),
       write_event});
  c.cycles = &recorder_->add_channel<CycleRecord, 256>(
      {kCycleTopic, "craned.CycleRecord", cycle_json_schema(), write_cycle_json});
  c.loop = &recorder_->add_channel<LoopMark, 16>(
      {kLoopTopic, "craned.LoopMark",
       schema_of("craned.LoopMark",
                 {{"kind", JsonType::kString, "start | shutdown"},
                  {"epoch_ns", JsonType::kInteger, "start: the loop's time zero (t_s = 0)"},
                  {"period_ns", JsonType::kInteger, "the loop period"}},
                 "The loop's start and the cycle in which it saw the shutdown request"),
       write_loop_mark});
  c.margins = &recorder_->add_channel<daemon::MarginUpdate, 16>(
      {kStopMarginTopic, "craned.StopMargin",
       schema_of("craned.StopMargin",
                 {{"region", JsonType::kInteger, "the state region"},
                  {"margin_m", JsonType::kNumber, "its reach margin"},
                  {"stop_time_margin_s", JsonType::kNumber, "its stop-time margin"},
                  {"reset_generation", JsonType::kInteger, "resets seen by the monitor"}},
                 "A stop-margin update the loop took from the stop monitor"),
       write_margin});
}

DaemonRecorder::~DaemonRecorder() {
  stop();
}

void DaemonRecorder::wrap(daemon::DaemonSystem& system) {
  const bool wait = setup_.backpressure;
  Channels& c = *channels_;
  system.swing_sensor = drivers::adopt_driver<drivers::SwingAngleSensor>(
      std::make_unique<RecordingSwingSensor>(std::move(system.swing_sensor), *c.swing, wait));
  for (std::size_t i = 0; i < system.range_scanners.size() && i < c.scans.size(); ++i) {
    const auto& spec = config_.drivers.range_scanners[i];
    system.range_scanners[i] =
        drivers::adopt_driver<drivers::RangeScanner>(std::make_unique<RecordingRangeScanner>(
            std::move(system.range_scanners[i]), *c.scans[i],
            spec.mount.value_or(drivers::ScannerMount{}), wait));
  }
  system.trolley_drive =
      drivers::adopt_driver<drivers::TrolleyDrive>(std::make_unique<RecordingTrolleyDrive>(
          std::move(system.trolley_drive), *c.feedback, *c.drive_commands, wait));
}

void DaemonRecorder::start() {
  recorder_->start();
}

void DaemonRecorder::stop() {
  if (recorder_) recorder_->stop();
}

RecordingStats DaemonRecorder::stats() const {
  const record::RecorderStats r = recorder_->stats();
  RecordingStats s;
  s.pushed = r.pushed;
  s.dropped = r.dropped;
  s.written = r.written;
  s.invalid_time = r.invalid_time;
  s.files = r.files_opened;
  s.chunks = r.chunks;
  s.error = r.error;
  s.current_file = r.current_file.string();
  for (const record::ChannelStats& c : r.channels) {
    if (c.dropped > 0) s.dropped_by_topic.emplace_back(c.topic, c.dropped);
  }
  return s;
}

void DaemonRecorder::started(TimeNs epoch_ns) {
  put(channels_->loop, setup_.backpressure, epoch_ns,
      LoopMark{LoopMark::Kind::kStart, epoch_ns, drivers::from_seconds(config_.loop.period_s)});
}

void DaemonRecorder::command(TimeNs now_ns, const dds::CommandRecord& c) {
  put(channels_->commands, setup_.backpressure, now_ns, c);
}

void DaemonRecorder::shutdown(TimeNs now_ns) {
  put(channels_->loop, setup_.backpressure, now_ns,
      LoopMark{LoopMark::Kind::kShutdown, 0, drivers::from_seconds(config_.loop.period_s)});
}

void DaemonRecorder::margin(TimeNs now_ns, const daemon::MarginUpdate& u) {
  put(channels_->margins, setup_.backpressure, now_ns, u);
}

void DaemonRecorder::event(const dds::EventRecord& e) {
  put(channels_->events, setup_.backpressure, static_cast<TimeNs>(e.stamp_ns), e);
}

void DaemonRecorder::cycle(TimeNs now_ns, const CycleRecord& r) {
  put(channels_->cycles, setup_.backpressure, now_ns, r);
}

}  // namespace craned::recording
