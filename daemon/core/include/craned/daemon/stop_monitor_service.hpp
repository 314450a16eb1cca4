// The stop-performance monitor's thread (issue 13; docs/safe-distance.md,
// "The stop-performance monitor"): the non-real-time half of the monitor.
//
//   control loop --StopChannels::items--> this thread:
//     a stop   -> safety::StopMonitor::record (judge, widen the region's
//                 margin when the stop needed more than predicted, persist
//                 the history durably), an EVENT_STOP_REPORT with the
//                 predicted and the observed reach and stop time, an
//                 EVENT_STOP_SHORT (the diagnostic) when it was short, an
//                 EVENT_STOP_LATE when it took longer than predicted, and
//                 the widened margins back to the loop
//                 (StopChannels::margins), which applies them with
//                 StatePredictor::widen_region / widen_region_stop_time;
//     a reset  -> StopMonitor::reset (who, when, the margins it removed;
//                 persisted) and an EVENT_INFO; the loop has already reset
//                 the predictor (RESET_STOP_MARGINS, at rest only).
//   History write failure (directory not writable, disk full): the stop is
//   judged and its margin widened in memory and sent to the loop all the
//   same (the loop never waits for the file); an EVENT_STOP_HISTORY_ERROR
//   (journal: error) names the file and the cause, and says the margins in
//   effect are the monitor's in memory while the file is behind: a restart
//   then would start from the file's older margins. Every write is the
//   whole history, so the next one that succeeds brings the file up to
//   date (an EVENT_INFO says so).
//   Loss: items the loop could not queue (StopChannels::items_dropped) are
//   reported by an EVENT_INFO (value = items lost so far; reason: how many
//   are new) and a warning in the journal, and counted in items_lost().
//
// The history file is stop_monitor.state_directory/stop-history.json
// (systemd: StateDirectory=craned, /var/lib/craned); with no state
// directory (the simulated demo) the history is kept in memory only.
// Start-up (constructor): a file that cannot be read or is malformed throws
// (the message names the file and the field): craned does not start. A file
// written for another model (LearnedModel::content_sha256) keeps its
// history, its margins are not applied. apply_startup_margins() then puts
// the file's margins onto the predictor, before the loop runs.
//
// Threads: construction, apply_startup_margins() and the counters: the
// start-up thread; start()/stop(): the start-up thread; poll_once(): the
// monitor thread (or a test, not while started). Never the real-time cycle.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "craned/daemon/stop_channels.hpp"
#include "craned/dds/event_hub.hpp"
#include "craned/safety/offline/stop_monitor.hpp"
#include "craned/safety/state_predictor.hpp"

namespace craned::daemon {

/// The history file in `state_directory` (empty directory: none).
std::string stop_history_file(const std::string& state_directory);

class StopMonitorService {
 public:
  /// `history_file` empty: in memory only. Throws std::runtime_error (the
  /// file and the field) for an unreadable or corrupt history, or when the
  /// file's directory does not exist.
  StopMonitorService(const std::string& history_file, const std::string& model_sha256, int regions,
                     StopChannels& channels, dds::EventPoster& events);
  ~StopMonitorService();
  StopMonitorService(const StopMonitorService&) = delete;
  StopMonitorService& operator=(const StopMonitorService&) = delete;

  /// The persisted margins (reach and stop time) of this model onto
  /// `predictor` (start-up, before the loop runs); returns how many regions
  /// were widened.
  int apply_startup_margins(safety::StatePredictor& predictor) const;

  void start();
  /// Handles what is still queued, then joins. Idempotent.
  void stop();
  /// Handles every queued item once; returns how many (tests step it).
  int poll_once();

  const safety::StopMonitor& monitor() const { return monitor_; }
  const std::string& history_file() const { return file_; }
  std::uint64_t stops() const { return stops_.load(); }
  std::uint64_t short_stops() const { return short_stops_.load(); }
  std::uint64_t late_stops() const { return late_stops_.load(); }
  std::uint64_t items_lost() const { return lost_reported_.load(); }
  /// Writes of the history that failed (each an EVENT_STOP_HISTORY_ERROR).
  std::uint64_t history_errors() const { return history_errors_.load(); }
  /// Margin updates still waiting for room in the loop's queue.
  std::size_t margins_pending() const { return pending_count_; }

 private:
  void handle(const StopItem& item);
  void send_margins();
  void history_failed(const std::string& why, dds::Mode mode);
  void history_written(dds::Mode mode);
  void post(dds::EventKind kind, double value, const std::string& reason, dds::Mode mode);

  std::string file_;
  safety::StopMonitor monitor_;
  StopChannels& channels_;
  dds::EventPoster& events_;
  std::uint64_t reset_generation_ = 0;
  // Regions whose margin must still reach the loop (its queue was full).
  std::vector<bool> pending_;
  std::size_t pending_count_ = 0;
  std::atomic<std::uint64_t> stops_{0};
  std::atomic<std::uint64_t> short_stops_{0};
  std::atomic<std::uint64_t> late_stops_{0};
  std::atomic<std::uint64_t> lost_reported_{0};
  std::atomic<std::uint64_t> history_errors_{0};
  bool history_behind_ = false;  // the last write failed (the monitor thread's)
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;  // guarded by mutex_
  std::thread thread_;
};

}  // namespace craned::daemon
