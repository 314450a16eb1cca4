// The stop-performance monitor (issue 13): every real braking is compared
// with what the state predictor promised at the decision. A stop that needed
// more than predicted widens the reach margin of that region of the
// envelope so that the next stop from the same state is predicted long
// enough: new region margin = old + (observed - predicted) + widen_extra_m.
// The stop time is judged the same way: a stop that took longer than
// predicted (late) widens the region's stop-time margin by (observed -
// predicted) + widen_extra_s. The zone uses the stop time as it uses the
// reach (x_d = reach + max(v_rel - v, 0) * stop_time: an approaching
// obstacle keeps coming until the crane is at rest), so a late stop makes
// the zone short for an approaching obstacle by closing speed x lateness:
// the same kind of broken promise as a short reach, treated alike.
// Margins are only ever raised here; reset() (an operator command) is the
// only way back to the learned model, and it is logged in the history.
//
// Persistence: one JSON file in craned's state directory
// (StateDirectory= of the unit), rewritten durably after every stop and
// every reset (write_durably: FILE.tmp in the same directory, fsync, rename
// over FILE, fsync the directory), so that a crash or power loss at any
// point leaves either the old or the new file whole, never a torn one. A
// FILE.tmp found at start-up is such an interrupted write: removed, never
// read (leftover_removed()).
//   {"format": 2, "model_sha256": "...", "region_margin_m": [...],
//    "region_stop_time_margin_s": [...],
//    "stops": [{t_s, v_mps, theta_rad, theta_dot_radps, region, predicted_reach_m,
//               observed_reach_m, stop_time_s, short, shortfall_m, region_margin_m,
//               predicted_stop_time_s, late, stop_time_excess_s,
//               region_stop_time_margin_s}, ...],
//    "resets": [{"wall_time": "...", "by": "...", "region_margin_m": [...],
//                "region_stop_time_margin_s": [...]}, ...]}
// Format 1 (before the stop time was judged) is read too: its stop-time
// margins are 0 and its stops were not judged on time (written back with
// predicted_stop_time_s and stop_time_excess_s null).
// The margins are keyed to the model's content digest: a file written for
// another model (relearned) keeps its history but its margins are not
// applied (the new model starts from its own learned margins).
//
// Threads: the monitor's own thread (file I/O, allocation); never the
// real-time cycle. The region margins it computes are applied to the
// StatePredictor by the thread that owns it (StatePredictor::widen_region).
#pragma once

#include <string>
#include <vector>

#include "craned/safety/stop_record.hpp"

namespace craned::safety {

struct StopVerdict {
  bool short_stop = false;   ///< observed > predicted
  double shortfall_m = 0.0;  ///< observed - predicted (> 0: short)
  int region = -1;
  double region_margin_m = 0.0;            ///< the region's margin after this stop
  bool stop_time_judged = true;            ///< false: a format-1 stop (no predicted stop time)
  bool late_stop = false;                  ///< observed stop time > predicted
  double stop_time_excess_s = 0.0;         ///< observed - predicted stop time (> 0: late)
  double region_stop_time_margin_s = 0.0;  ///< the region's stop-time margin after this stop
};

struct StopEntry {
  StopRecord record;
  StopVerdict verdict;
};

struct ResetEntry {
  std::string wall_time;                          ///< UTC, ISO 8601
  std::string by;                                 ///< who ordered it
  std::vector<double> region_margin_m;            ///< the margins it removed
  std::vector<double> region_stop_time_margin_s;  ///< the stop-time margins it removed
};

/// The file's content (crane-stops lists it).
struct StopHistory {
  std::string model_sha256;
  std::vector<double> region_margin_m;
  std::vector<double> region_stop_time_margin_s;
  std::vector<StopEntry> stops;
  std::vector<ResetEntry> resets;
};

/// The temporary file write_durably() writes before its rename (FILE.tmp).
std::string stop_history_temp_file(const std::string& file);

/// Replaces `file` with `text` durably: stop_history_temp_file(file) in the
/// same directory, written whole and fsync'ed, renamed over `file`, then the
/// directory fsync'ed. Throws std::runtime_error naming the file and the
/// system's reason (the temporary file removed); `file` is then unchanged.
void write_durably(const std::string& file, const std::string& text);

/// Reads a history file; throws std::runtime_error naming the file and the
/// field when it is unreadable or malformed.
StopHistory read_stop_history(const std::string& file);

class StopMonitor {
 public:
  /// `file`: the history in the state directory (empty: kept in memory
  /// only, never persisted: the simulated demo without a state directory); `model_sha256`: the
  /// learned model's content digest; `regions`: StatePredictor::region_count().
  /// Reads the file if it exists (throws std::runtime_error naming the file
  /// and the field when it is unreadable or malformed: a corrupt history is
  /// not silently dropped).
  /// `widen_extra_m` / `widen_extra_s`: added beyond the shortfall /
  /// lateness when a region is widened (5 mm; one loop period of 50 ms, the
  /// resolution of the loop's observed stop time).
  StopMonitor(std::string file, std::string model_sha256, int regions, double widen_extra_m = 0.005,
              double widen_extra_s = 0.05);

  /// Judges one braking, widens its region's margin when it was short,
  /// appends it to the history and writes the file. Throws
  /// std::invalid_argument on a bad record (non-finite values, region out of
  /// range: nothing changes) and std::runtime_error on a write error (the
  /// stop is judged and its margin widened in memory all the same: the
  /// file is behind until the next write succeeds, which writes it all).
  StopVerdict record(const StopRecord& stop);

  /// Operator command: every region margin (reach and stop time) back to 0
  /// (the learned model), logged with `by` and the margins it removed; written at once. A write
  /// error throws std::runtime_error after the reset took effect in memory.
  void reset(const std::string& by);

  const std::vector<double>& region_margins_m() const { return margins_; }
  const std::vector<double>& region_stop_time_margins_s() const { return time_margins_; }
  const std::vector<StopEntry>& history() const { return stops_; }
  const std::vector<ResetEntry>& resets() const { return resets_; }
  /// True when the file's margins were written for another model (ignored).
  bool margins_from_other_model() const { return other_model_; }
  /// True when the constructor removed a FILE.tmp left by an interrupted write.
  bool leftover_removed() const { return leftover_removed_; }

 private:
  void write() const;

  std::string file_;
  std::string sha_;
  double extra_m_;
  double extra_s_;
  std::vector<double> margins_;
  std::vector<double> time_margins_;
  std::vector<StopEntry> stops_;
  std::vector<ResetEntry> resets_;
  bool other_model_ = false;
  bool leftover_removed_ = false;
};

}  // namespace craned::safety
