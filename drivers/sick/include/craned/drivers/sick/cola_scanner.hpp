// `sick_cola`: a RangeScanner for SICK LMS1xx / TiM5xx lidars speaking CoLa A
// (ASCII) over TCP (port 2111).
//
// Threads:
//   start-up thread - configure(), activate(), deactivate(), stats()
//   I/O thread      - owned by the driver, not real-time: connects (with a
//                     timeout), runs the start-up handshake, receives and
//                     parses the scans, reconnects with exponential back-off.
//                     It may block in poll() and log; it never allocates per scan.
//   RT thread       - read() only: takes the newest complete scan from a
//                     triple buffer (LatestBuffer), no lock, no allocation,
//                     no system call.
//
// What read() returns:
//   - false until the first scan arrived;
//   - the newest scan, header.sequence counting every scan the I/O thread
//     accepted (a jump means scans the loop did not pick up);
//   - header.valid = false when the device status was not "0 0", when the
//     angular geometry does not match the expected one, or when the scan is
//     stale: no new scan for stale_after_s (by the caller's clock). A stale
//     read returns the old scan again, its sequence unchanged.
//   - header.stamp_ns: CLOCK_MONOTONIC when its telegram was complete on the
//     I/O thread (the measurement is older by up to one scan period plus the
//     transmission). The daemon's loop clock is CLOCK_MONOTONIC in real time.
// Ranges are in the scanner's own frame (RangeScan's comment); mounting is
// perception's business.
//
// YAML parameters (all but host optional):
//   host: "192.168.0.1"       port: 2111 (1..65535)
//   connect_timeout_s: 2      reply_timeout_s: 2      ready_timeout_s: 30
//   reconnect_min_s: 0.5      reconnect_max_s: 10 (>= reconnect_min_s)
//   stale_after_s: 0.25       silence_reconnect_s: 2 (> stale_after_s): no scan
//                             for this long on a connection -> reconnect
//   activate_timeout_s: 10    activate() waits this long for the first scan
//   range_min_m: 0.05         range_max_m: 20 (> range_min_m)
//   x_axis_angle_deg: 90      telegram angle of the scanner's x axis
//   expected_angle_step_deg: 0  (0 = not checked) e.g. 0.5
//   expected_fov_deg: 0         (0 = not checked) e.g. 270: (count-1)*step
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/driver.hpp"
#include "craned/drivers/sick/cola.hpp"
#include "craned/drivers/sick/latest_buffer.hpp"
#include "craned/drivers/sick/session.hpp"

namespace craned::drivers::sick {

struct ColaScannerConfig {
  std::string host;
  int port = 2111;
  double connect_timeout_s = 2.0;
  double reply_timeout_s = 2.0;
  double ready_timeout_s = 30.0;
  double reconnect_min_s = 0.5;
  double reconnect_max_s = 10.0;
  double stale_after_s = 0.25;
  double silence_reconnect_s = 2.0;
  double activate_timeout_s = 10.0;
  double range_min_m = 0.05;
  double range_max_m = 20.0;
  double x_axis_angle_deg = 90.0;
  double expected_angle_step_deg = 0.0;
  double expected_fov_deg = 0.0;

  /// Reads and checks every key (unknown keys are errors: calls finish()).
  /// Throws config::ConfigError naming the key and the value.
  static ColaScannerConfig read(config::MapReader& params);
};

/// Counters for the operator and the tests (a snapshot; not for the RT thread).
struct ColaScannerStats {
  std::uint64_t connect_attempts = 0;
  std::uint64_t connect_failures = 0;
  std::uint64_t startup_failures = 0;
  std::uint64_t sessions = 0;             ///< handshakes that reached streaming
  std::uint64_t disconnects = 0;          ///< connections that ended (any reason)
  std::uint64_t scans = 0;                ///< scans accepted and handed to read()
  std::uint64_t bad_status_scans = 0;     ///< device status != "0 0" (handed on, invalid)
  std::uint64_t geometry_mismatches = 0;  ///< step / field of view unexpected (invalid)
  std::uint64_t parse_errors = 0;         ///< LMDscandata telegrams discarded
  std::uint64_t parse_errors_by[kScanErrorCount] = {};  ///< index: ScanError
  std::uint64_t lost_telegrams = 0;                     ///< gaps in the device's telegram counter
  std::uint64_t other_telegrams = 0;                    ///< non-scan telegrams while streaming
  FramerStats framer;               ///< junk bytes, oversized and truncated frames
  std::uint64_t partial_reads = 0;  ///< TCP reads that ended inside a telegram
  std::uint64_t stale_events = 0;   ///< fresh -> stale transitions seen by read()
  bool stale = true;                ///< as of the last read()
  bool streaming = false;           ///< the I/O thread is receiving scans now
  std::string last_error;           ///< the newest connection / handshake / parse problem
};

class ColaScanner final : public RangeScanner {
 public:
  ColaScanner();
  ~ColaScanner() override;
  ColaScanner(const ColaScanner&) = delete;
  ColaScanner& operator=(const ColaScanner&) = delete;

  /// Only while inactive (throws std::logic_error otherwise).
  void configure(const DriverParameters& params) override;
  /// Starts the I/O thread and waits (up to activate_timeout_s) for the first
  /// scan. On failure the thread is stopped again and the message says why.
  Result activate(TimeNs now) override;
  /// Stops the I/O thread (closes the connection). Never fails.
  void deactivate(TimeNs now) override;
  /// RT. See the top of this file.
  bool read(TimeNs now, RangeScan& out) override;

  const ColaScannerConfig& config() const { return config_; }
  ColaScannerStats stats() const;

 private:
  /// Written by the I/O thread (and read() for the stale fields), read by stats().
  struct Counters {
    std::atomic<std::uint64_t> connect_attempts{0}, connect_failures{0}, startup_failures{0},
        sessions{0}, disconnects{0}, scans{0}, bad_status_scans{0}, geometry_mismatches{0},
        parse_errors{0}, lost_telegrams{0}, other_telegrams{0}, junk_bytes{0}, oversized_frames{0},
        truncated_frames{0}, frames{0}, partial_reads{0}, stale_events{0};
    std::atomic<std::uint64_t> parse_errors_by[kScanErrorCount] = {};
    std::atomic<bool> stale{true}, streaming{false};
  };

  void io_main();
  void run_session();
  void on_scan_telegram(std::string_view payload, TimeNs now);
  void set_error(std::string message);
  bool wait_stop(TimeNs until_mono_ns);

  ColaScannerConfig config_;
  bool configured_ = false;
  ScanParseOptions parse_options_;

  // I/O thread <-> everyone.
  std::thread io_thread_;
  std::atomic<bool> stop_{false};
  int stop_fd_ = -1;  ///< eventfd that wakes the I/O thread's poll()
  LatestBuffer<RangeScan> latest_;
  Framer framer_;
  Counters counters_;
  mutable std::mutex error_mutex_;
  std::string last_error_;

  // I/O thread only.
  std::uint32_t next_sequence_ = 1;
  bool have_telegram_counter_ = false;
  std::uint32_t last_telegram_counter_ = 0;
  TimeNs last_scan_mono_ns_ = 0;
  bool got_scan_this_session_ = false;
  ReconnectBackoff backoff_{0, 0};

  // RT thread only.
  bool have_scan_ = false;
  StaleMonitor stale_{0};
};

}  // namespace craned::drivers::sick
