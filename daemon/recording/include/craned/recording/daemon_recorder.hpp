// The daemon's recording (issue 14; docs/replay.md): every sample each
// driver delivered at the driver interface, every call on the drive, every
// DDS command the loop took, every event the loop pushed, each cycle's
// record, and the loop's start and shutdown, into MCAP files through the
// recorder thread (craned/record/recorder.hpp).
//
//   DaemonRecorder rec(config, options);   // channels, metadata, attachments
//   rec.wrap(system);                      // drivers -> recording decorators
//   loop.set_tap(&rec);                    // the loop's own channels
//   rec.start();                           // first file, recorder thread
//   ... activate, run the loop, deactivate ...
//   rec.stop();                            // drains, closes the file
//
// Channels (topic: schema; the JSON of each: docs/replay.md):
//   /craned/swing_sensor/sample          craned.SwingSample      every read()
//   /craned/range_scanner/<name>/scan    foxglove.LaserScan(+)   every new scan
//   /craned/trolley_drive/feedback       craned.DriveFeedback    every read()
//   /craned/trolley_drive/command        craned.DriveCommand     every call on the drive
//   /craned/dds/command                  craned.Command          every DDS command taken
//   /craned/event                        craned.Event            every loop event (verdicts too)
//   /craned/cycle                        craned.CycleRecord      every cycle (daemon/records)
//   /craned/loop                         craned.LoopMark         start (epoch), shutdown
//   /craned/stop_margin                  craned.StopMargin       every stop-margin update taken
// Log time of each message: the loop clock's ns (the event's own stamp).
//
// Metadata "craned.run" (in every file): craned's version line, git
// describe, package version, the configuration file's path and SHA-256, the
// crane file's and the learned model's, the loop period, the clock
// (real|sim), the scanners' names; attachments: the three files' text.
//
// The cycle side (the decorators and the LoopTap calls) copies a fixed-size
// record into the channel's SPSC queue: no allocation, no lock, no file. A
// full queue drops the record and counts it (stats(), the run summary's
// "record" object, the log line at stop) - except with `backpressure`
// (simulated time only, like the telemetry): the loop then waits for room,
// so a --clock sim recording is complete.
//
// Threads: construction, wrap(), start(), stop(), stats(): the start-up
// thread; the decorators' calls and the LoopTap calls: the control thread
// (and the drivers' activate/deactivate on the start-up thread before the
// control thread starts and after it joined). The recorder (this object)
// must outlive every call on the wrapped drivers.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "craned/daemon/daemon_config.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/daemon/loop_tap.hpp"
#include "craned/record/recorder.hpp"

namespace craned::recording {

inline constexpr const char* kDdsCommandTopic = "/craned/dds/command";
inline constexpr const char* kEventTopic = "/craned/event";
inline constexpr const char* kCycleTopic = "/craned/cycle";
inline constexpr const char* kLoopTopic = "/craned/loop";
inline constexpr const char* kStopMarginTopic = "/craned/stop_margin";
inline constexpr const char* kRunMetadata = "craned.run";
inline constexpr const char* kConfigAttachment = "craned.yaml";
inline constexpr const char* kCraneAttachment = "crane.yaml";
inline constexpr const char* kModelAttachment = "safe-distance.yaml";

/// What the recording is told besides the configuration.
struct RecordingSetup {
  std::string file;           ///< craned --record FILE (one file); empty: config.record
  std::string clock;          ///< "real" | "sim" (metadata)
  bool backpressure = false;  ///< simulated time: wait for room instead of dropping
};

/// The RecorderOptions of a setup (file, or the record: section's folder and
/// limits), with the metadata and attachments. Throws std::runtime_error
/// naming the file that cannot be read.
record::RecorderOptions recorder_options(const daemon::DaemonConfig& config,
                                         const RecordingSetup& setup);

/// One JSON object per cycle record, every field of the table (doubles round
/// trip, NaN "NaN"; mode as its name). crane-replay compares these.
void write_cycle_json(const daemon::CycleRecord& r, record::JsonWriter& w);
const std::string& cycle_json_schema();
/// The DDS command back from its JSON (crane-replay feeds it again).
dds::CommandRecord read_command_json(const std::string& json);

struct RecordingStats {
  std::uint64_t pushed = 0, dropped = 0, written = 0, invalid_time = 0;
  std::uint64_t files = 0, chunks = 0;
  std::string error;
  std::string current_file;
  std::vector<std::pair<std::string, std::uint64_t>> dropped_by_topic;  ///< the non-zero ones
};
/// {"file": ..., "messages_written": n, "messages_dropped": n,
///  "dropped_by_topic": {...}, "files": n, "chunks": n, "error": "..."|null}
std::string recording_stats_json(const RecordingStats& s);

class DaemonRecorder final : public daemon::LoopTap {
 public:
  DaemonRecorder(const daemon::DaemonConfig& config, const RecordingSetup& setup);
  ~DaemonRecorder() override;
  DaemonRecorder(const DaemonRecorder&) = delete;
  DaemonRecorder& operator=(const DaemonRecorder&) = delete;

  /// Replaces each driver of `system` by a decorator that records what it
  /// delivers and is told (before the drivers are activated).
  void wrap(daemon::DaemonSystem& system);
  void start();  ///< throws when the first file cannot be created
  void stop();   ///< idempotent
  RecordingStats stats() const;

  // daemon::LoopTap (RT)
  void started(daemon::TimeNs epoch_ns) override;
  void command(daemon::TimeNs now_ns, const dds::CommandRecord& c) override;
  void shutdown(daemon::TimeNs now_ns) override;
  void margin(daemon::TimeNs now_ns, const daemon::MarginUpdate& u) override;
  void event(const dds::EventRecord& e) override;
  void cycle(daemon::TimeNs now_ns, const daemon::CycleRecord& r) override;

  struct Channels;  ///< the typed channels (daemon_recorder.cpp)

 private:
  const daemon::DaemonConfig& config_;
  RecordingSetup setup_;
  std::unique_ptr<record::Recorder> recorder_;
  std::unique_ptr<Channels> channels_;
};

}  // namespace craned::recording
