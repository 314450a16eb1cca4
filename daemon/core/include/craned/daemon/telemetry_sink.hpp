// The telemetry thread: drains the control loop's CycleRecords
// (TelemetryQueue) and
//   * writes them to the CSV log (--log run.csv), one row per cycle;
//   * feeds the run summary (SummaryAccumulator);
//   * keeps the newest record for the console status line (--status) and
//     the systemd STATUS= line, both produced by the main thread.
// It polls the queue every poll_interval (the queue cannot wake it) and
// drains what is left when stopped.
//
// Write errors of the CSV (a failed fprintf, fflush or fclose, the stream's
// error flag: disk full, /dev/full, I/O error) are detected: from the first
// one on the CSV is not written any more, and write_error() says what failed,
// naming the file (craned logs it at once and exits 3). The summary and the
// status line go on. The header is flushed at construction, so a file that
// cannot take any data at all fails there.
//
// Threads: its own (normal priority); latest() and summary() from any thread.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "craned/daemon/run_summary.hpp"
#include "craned/daemon/telemetry.hpp"

namespace craned::daemon {

/// The CSV header line (without newline) and one row: every field of the
/// cycle record's table, in its order (craned/records/cycle_fields.hpp).
std::string csv_header();
std::string csv_row(const CycleRecord& r);

/// "t=3.20 s MOVING x=0.612 m v=0.180 m/s theta=+0.0041 rad zone=0.71 m obstacle=0.59 m"
std::string status_line(const CycleRecord& r);

class TelemetrySink {
 public:
  /// `csv_path` empty: no CSV. Throws std::runtime_error naming the file
  /// when it cannot be created or the header cannot be written.
  TelemetrySink(TelemetryQueue& queue, SummaryAccumulator summary, const std::string& csv_path,
                std::chrono::milliseconds poll_interval = std::chrono::milliseconds(10));
  ~TelemetrySink();
  TelemetrySink(const TelemetrySink&) = delete;
  TelemetrySink& operator=(const TelemetrySink&) = delete;

  void start();
  /// Drains the queue, flushes and closes the CSV and joins. Idempotent.
  void stop();
  /// The first write error of the CSV ("<path>: <what>"); nullopt when none.
  std::optional<std::string> write_error() const;

  std::optional<CycleRecord> latest() const;
  safety::ScenarioSummary summary() const;
  std::uint64_t records() const;

 private:
  void main();
  void drain();
  /// Records the first CSV write error (`what` and errno) and stops writing.
  void csv_failed(const char* what, int err);

  TelemetryQueue& queue_;
  std::chrono::milliseconds poll_;
  std::string csv_path_;
  std::FILE* csv_ = nullptr;
  std::optional<std::string> write_error_;  // guarded by mutex_
  mutable std::mutex mutex_;  // guards summary_ and latest_ (never taken by the RT thread)
  SummaryAccumulator summary_;
  std::optional<CycleRecord> latest_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace craned::daemon
