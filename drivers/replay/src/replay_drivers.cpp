#include "craned/drivers/replay/replay_drivers.hpp"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "craned/drivers/parameter_reader.hpp"
#include "craned/record/mcap.hpp"

namespace craned::drivers::replay {

std::string resolve_file(const std::string& source, const std::string& file) {
  const std::filesystem::path p(file);
  if (p.is_absolute()) return file;
  return (std::filesystem::path(source).parent_path() / p).lexically_normal().string();
}

namespace {

template <typename Fn>
void each_message(const std::string& file, Fn&& fn) {
  if (!std::filesystem::is_regular_file(file)) {
    throw std::runtime_error(file + ": no such recording");
  }
  try {
    const auto reader = record::mcap::McapReader::open(file);
    reader.for_each_message(fn);
  } catch (const record::mcap::McapError& e) {
    throw std::runtime_error(file + ": not a complete MCAP recording (" + e.what() +
                             "; a recording cut short by a crash is read with mcap::recover())");
  }
}

/// Reads `topic` and parses each message with `parse`; errors name the
/// message. Throws ConfigError at `key` of `r` (the parameters).
template <typename T, typename Parse>
std::vector<std::pair<TimeNs, T>> load_stream(config::MapReader& r, const char* key,
                                              const std::string& file, std::string_view topic,
                                              Parse&& parse) {
  std::vector<std::pair<TimeNs, std::string>> raw;
  try {
    raw = read_topic(file, topic);
  } catch (const std::exception& e) {
    r.fail(key, e.what());
  }
  if (raw.empty()) {
    r.fail(key, file + ": the recording has no message on " + std::string(topic) +
                    " (recorded by craned --record; docs/replay.md)");
  }
  std::vector<std::pair<TimeNs, T>> out;
  out.reserve(raw.size());
  for (std::size_t i = 0; i < raw.size(); ++i) {
    try {
      out.emplace_back(raw[i].first, parse(nlohmann::json::parse(raw[i].second)));
    } catch (const std::exception& e) {
      r.fail(key, file + ": message " + std::to_string(i) + " of " + std::string(topic) +
                      " (log time " + std::to_string(raw[i].first) + " ns): " + e.what());
    }
  }
  return out;
}

Result check_times(const std::string& what, TimeNs now, TimeNs first, TimeNs last) {
  if (now > last) {
    return Result::failure(what + ": the recording ends at " + std::to_string(last) +
                           " ns, before the replay starts at " + std::to_string(now) + " ns");
  }
  (void)first;
  return Result::success();
}

std::string read_file_parameter(config::MapReader& r, const DriverParameters& params) {
  const std::string file = r.string("file");
  if (file.empty()) r.fail("file", "must name the recording (.mcap)");
  return resolve_file(params.source, file);
}

}  // namespace

std::vector<std::pair<TimeNs, std::string>> read_topic(const std::string& file,
                                                       std::string_view topic) {
  std::vector<std::pair<TimeNs, std::string>> out;
  each_message(file, [&](const record::mcap::MessageView& m) {
    if (m.channel == nullptr || m.channel->topic != topic) return;
    out.emplace_back(static_cast<TimeNs>(m.log_time),
                     std::string(reinterpret_cast<const char*>(m.data.data()), m.data.size()));
  });
  return out;
}

std::vector<std::string> recorded_scanners(const std::string& file) {
  if (!std::filesystem::is_regular_file(file)) {
    throw std::runtime_error(file + ": no such recording");
  }
  std::set<std::string> names;
  try {
    const auto reader = record::mcap::McapReader::open(file);
    for (const auto& [id, ch] : reader.channels()) {
      const std::string& t = ch.topic;
      if (t.size() > kScanTopicPrefix.size() + kScanTopicSuffix.size() &&
          t.compare(0, kScanTopicPrefix.size(), kScanTopicPrefix) == 0 &&
          t.compare(t.size() - kScanTopicSuffix.size(), kScanTopicSuffix.size(),
                    kScanTopicSuffix) == 0) {
        names.insert(t.substr(kScanTopicPrefix.size(),
                              t.size() - kScanTopicPrefix.size() - kScanTopicSuffix.size()));
      }
    }
  } catch (const record::mcap::McapError& e) {
    throw std::runtime_error(file + ": not a complete MCAP recording (" + e.what() + ")");
  }
  return {names.begin(), names.end()};
}

// ---- swing sensor -----------------------------------------------------------

void ReplaySwingSensor::configure(const DriverParameters& params) {
  config::MapReader r = read_parameters(params);
  file_ = read_file_parameter(r, params);
  stream_.load(load_stream<SwingSample>(r, "file", file_, kSwingTopic, read_swing));
  r.finish();
}

Result ReplaySwingSensor::activate(TimeNs now) {
  if (stream_.empty()) return Result::failure("replay swing sensor: not configured");
  return check_times("replay swing sensor " + file_, now, stream_.first_time(),
                     stream_.last_time());
}

SwingSample ReplaySwingSensor::read(TimeNs now) {
  const SwingSample* s = stream_.at(now);
  return s != nullptr ? *s : SwingSample{};
}

// ---- range scanner ----------------------------------------------------------

void ReplayRangeScanner::configure(const DriverParameters& params) {
  config::MapReader r = read_parameters(params);
  file_ = read_file_parameter(r, params);
  std::vector<std::string> names;
  try {
    names = recorded_scanners(file_);
  } catch (const std::exception& e) {
    r.fail("file", e.what());
  }
  if (r.has("scanner")) {
    scanner_ = r.string("scanner");
    if (std::find(names.begin(), names.end(), scanner_) == names.end()) {
      std::string known;
      for (const std::string& n : names) known += (known.empty() ? "" : ", ") + n;
      r.fail("scanner", "'" + scanner_ + "': " + file_ + " has no scans of that scanner (it has: " +
                            (known.empty() ? "none" : known) + ")");
    }
  } else if (names.size() == 1) {
    scanner_ = names.front();
  } else {
    r.fail("file", file_ + ": " + std::to_string(names.size()) +
                       " scanners recorded: name one with `scanner:`");
  }
  stream_.load(load_stream<RangeScan>(r, "file", file_, scan_topic(scanner_), read_scan));
  r.finish();
}

Result ReplayRangeScanner::activate(TimeNs now) {
  if (stream_.empty()) return Result::failure("replay range scanner: not configured");
  return check_times("replay range scanner " + scanner_ + " " + file_, now, stream_.first_time(),
                     stream_.last_time());
}

bool ReplayRangeScanner::read(TimeNs now, RangeScan& out) {
  const RangeScan* s = stream_.at(now);
  if (s == nullptr) return false;
  out = *s;
  return true;
}

// ---- trolley drive ----------------------------------------------------------

void ReplayTrolleyDrive::configure(const DriverParameters& params) {
  config::MapReader r = read_parameters(params);
  file_ = read_file_parameter(r, params);
  stream_.load(
      load_stream<DriveFeedback>(r, "file", file_, kDriveFeedbackTopic, read_drive_feedback));
  // The recorded commands (none is fine: a recording of a drive never commanded).
  recorded_commands_.clear();
  try {
    for (const auto& [t, text] : read_topic(file_, kDriveCommandTopic)) {
      recorded_commands_.emplace_back(t, read_drive_command(nlohmann::json::parse(text)));
    }
  } catch (const std::exception& e) {
    r.fail("file", file_ + ": " + std::string(kDriveCommandTopic) + ": " + e.what());
  }
  r.finish();
  captured_.clear();
  captured_.reserve(recorded_commands_.size() + kExtraCommands);
  captured_dropped_ = 0;
}

Result ReplayTrolleyDrive::activate(TimeNs now) {
  if (stream_.empty()) return Result::failure("replay trolley drive: not configured");
  capture(now, DriveCommand::Kind::kActivate, 0.0);
  return check_times("replay trolley drive " + file_, now, stream_.first_time(),
                     stream_.last_time());
}

DriveFeedback ReplayTrolleyDrive::read(TimeNs now) {
  const DriveFeedback* f = stream_.at(now);
  return f != nullptr ? *f : DriveFeedback{};
}

}  // namespace craned::drivers::replay
