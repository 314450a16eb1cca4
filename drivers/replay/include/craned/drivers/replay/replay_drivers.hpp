// Replay drivers (`type: replay`): the swing sensor, a range scanner and the
// trolley drive of a recording (craned --record, docs/replay.md) delivered
// again through the driver interface, each sample at the loop clock time it
// was delivered at in the recording, so that the loop run on the same clock
// times (the sim clock: craned --clock sim, crane-replay) sees exactly what
// the recorded loop saw.
//
//   drivers:
//     swing_sensor:   {type: replay, parameters: {file: run.mcap}}
//     range_scanners:
//       - name: front
//         type: replay
//         mount: {...}
//         parameters: {file: run.mcap, scanner: front}   # scanner: the recorded
//                                      # name (optional when the file has one scanner)
//     trolley_drive:  {type: replay, parameters: {file: run.mcap}}
//
// `file` is relative to the configuration's folder. configure() reads the
// whole stream of its topic up front (recorded_samples.hpp): a missing file,
// a file cut short (no footer: recover it first), a broken message or a
// recording without that stream is a config::ConfigError naming the file and
// the reason. read() then only walks an index: RT, no allocation.
//
// read(now) gives the newest recorded sample delivered at or before `now`
// (before the first: a swing or drive sample that is not valid, sequence 0;
// a scanner: no scan). After the last the last one stays (its sequence no
// longer advances: the loop's freshness monitor makes the stream stale and
// the loop faults, as with a sensor that went silent).
//
// The drive replays the recorded feedback whatever it is commanded (the
// recording is open loop: with another configuration the loop's commands
// differ but the trolley moves as recorded); every call is captured
// (captured(), capacity fixed at configure(): the recorded count plus
// kExtraCommands; beyond it counted in captured_dropped()).
//
// Threads: configure/activate/deactivate at start-up; read() and the drive's
// commands in the cycle (RT); captured() after the loop stopped.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "craned/drivers/driver.hpp"
#include "craned/drivers/replay/recorded_samples.hpp"

namespace craned::drivers::replay {

/// The file named by a replay driver's parameters, resolved against the
/// configuration's folder (`source` is the configuration file).
std::string resolve_file(const std::string& source, const std::string& file);

/// Every message of `topic` in `file` in file order, as (log time, JSON
/// text). Throws std::runtime_error naming the file (and the record) when it
/// cannot be read.
std::vector<std::pair<TimeNs, std::string>> read_topic(const std::string& file,
                                                       std::string_view topic);
/// The scanner names of the recording's scan topics, sorted.
std::vector<std::string> recorded_scanners(const std::string& file);

/// A recorded stream and the walk along it (RT after load).
template <typename T>
class RecordedStream {
 public:
  void load(std::vector<std::pair<TimeNs, T>> samples) {
    samples_ = std::move(samples);
    next_ = 0;
  }
  /// The newest sample with a time <= now, or nullptr before the first.
  const T* at(TimeNs now) {
    while (next_ < samples_.size() && samples_[next_].first <= now) ++next_;
    return next_ == 0 ? nullptr : &samples_[next_ - 1].second;
  }
  std::size_t size() const { return samples_.size(); }
  bool empty() const { return samples_.empty(); }
  TimeNs first_time() const { return samples_.front().first; }
  TimeNs last_time() const { return samples_.back().first; }

 private:
  std::vector<std::pair<TimeNs, T>> samples_;
  std::size_t next_ = 0;
};

class ReplaySwingSensor final : public SwingAngleSensor {
 public:
  void configure(const DriverParameters& params) override;
  Result activate(TimeNs now) override;
  void deactivate(TimeNs) override {}
  SwingSample read(TimeNs now) override;
  const std::string& file() const { return file_; }

 private:
  std::string file_;
  RecordedStream<SwingSample> stream_;
};

class ReplayRangeScanner final : public RangeScanner {
 public:
  void configure(const DriverParameters& params) override;
  Result activate(TimeNs now) override;
  void deactivate(TimeNs) override {}
  bool read(TimeNs now, RangeScan& out) override;
  const std::string& scanner() const { return scanner_; }

 private:
  std::string file_;
  std::string scanner_;
  RecordedStream<RangeScan> stream_;
};

class ReplayTrolleyDrive final : public TrolleyDrive {
 public:
  static constexpr std::size_t kExtraCommands = 4096;
  void configure(const DriverParameters& params) override;
  Result activate(TimeNs now) override;
  void deactivate(TimeNs now) override { capture(now, DriveCommand::Kind::kDeactivate, 0.0); }
  void enable(TimeNs now) override { capture(now, DriveCommand::Kind::kEnable, 0.0); }
  void disable(TimeNs now) override { capture(now, DriveCommand::Kind::kDisable, 0.0); }
  void quick_stop(TimeNs now) override { capture(now, DriveCommand::Kind::kQuickStop, 0.0); }
  void fault_reset(TimeNs now) override { capture(now, DriveCommand::Kind::kFaultReset, 0.0); }
  void command_force(TimeNs now, double force_n) override {
    capture(now, DriveCommand::Kind::kForce, force_n);
  }
  void command_velocity(TimeNs now, double velocity_mps) override {
    capture(now, DriveCommand::Kind::kVelocity, velocity_mps);
  }
  DriveFeedback read(TimeNs now) override;

  /// The calls the loop made, in order, with their times.
  const std::vector<std::pair<TimeNs, DriveCommand>>& captured() const { return captured_; }
  std::uint64_t captured_dropped() const { return captured_dropped_; }
  /// The calls of the recording (to compare with captured()).
  const std::vector<std::pair<TimeNs, DriveCommand>>& recorded_commands() const {
    return recorded_commands_;
  }

 private:
  void capture(TimeNs now, DriveCommand::Kind kind, double value) {
    if (captured_.size() < captured_.capacity()) {
      captured_.emplace_back(now, DriveCommand{kind, value});
    } else {
      ++captured_dropped_;
    }
  }
  std::string file_;
  RecordedStream<DriveFeedback> stream_;
  std::vector<std::pair<TimeNs, DriveCommand>> recorded_commands_;
  std::vector<std::pair<TimeNs, DriveCommand>> captured_;
  std::uint64_t captured_dropped_ = 0;
};

}  // namespace craned::drivers::replay
