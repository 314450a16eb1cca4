#include "craned/daemon/stop_monitor_service.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "craned/dds/participant.hpp"

namespace craned::daemon {
namespace {

std::string mm(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f mm", m * 1e3);
  return b;
}
std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f s", s);
  return b;
}
std::string metres(double m) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4f m", m);
  return b;
}

std::string checked_file(const std::string& file) {
  if (file.empty()) return file;
  const std::filesystem::path dir = std::filesystem::path(file).parent_path();
  std::error_code ec;
  if (!dir.empty() && !std::filesystem::is_directory(dir, ec)) {
    throw std::runtime_error("stop_monitor.state_directory: " + dir.string() +
                             " is not a directory (systemd's StateDirectory=craned creates "
                             "/var/lib/craned)");
  }
  return file;
}

}  // namespace

std::string stop_history_file(const std::string& state_directory) {
  if (state_directory.empty()) return {};
  return (std::filesystem::path(state_directory) / "stop-history.json").string();
}

StopMonitorService::StopMonitorService(const std::string& history_file,
                                       const std::string& model_sha256, int regions,
                                       StopChannels& channels, dds::EventPoster& events)
    : file_(checked_file(history_file)),
      monitor_(file_, model_sha256, regions),
      channels_(channels),
      events_(events),
      pending_(static_cast<std::size_t>(regions), false) {}

StopMonitorService::~StopMonitorService() {
  stop();
}

int StopMonitorService::apply_startup_margins(safety::StatePredictor& predictor) const {
  if (monitor_.margins_from_other_model()) return 0;
  int widened = 0;
  const auto& m = monitor_.region_margins_m();
  const auto& t = monitor_.region_stop_time_margins_s();
  for (std::size_t r = 0; r < m.size(); ++r) {
    const bool reach = m[r] > 0.0 && predictor.widen_region(static_cast<int>(r), m[r]);
    const bool time = t[r] > 0.0 && predictor.widen_region_stop_time(static_cast<int>(r), t[r]);
    if (reach || time) ++widened;
  }
  return widened;
}

void StopMonitorService::start() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = false;
  }
  thread_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      lock.unlock();
      try {
        poll_once();
      } catch (const std::exception& e) {
        // A history that cannot be written is logged; the stops still reach
        // the loop's predictor (the margins are in memory).
        spdlog::error("stop monitor: {}", e.what());
      }
      lock.lock();
      cv_.wait_for(lock, std::chrono::milliseconds(50), [this] { return stop_; });
    }
  });
}

void StopMonitorService::stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  try {
    poll_once();
  } catch (const std::exception& e) {
    spdlog::error("stop monitor: {}", e.what());
  }
}

void StopMonitorService::post(dds::EventKind kind, double value, const std::string& reason,
                              dds::Mode mode) {
  dds::StateRecord at;
  at.mode = mode;
  events_.post(dds::make_event(kind, dds::monotonic_ns(), mode, mode, at, value, reason));
}

int StopMonitorService::poll_once() {
  int n = 0;
  StopItem item;
  while (channels_.items.try_pop(item)) {
    handle(item);
    ++n;
  }
  const std::uint64_t lost = channels_.items_dropped.load(std::memory_order_relaxed);
  if (lost > lost_reported_.load()) {
    post(dds::EventKind::kInfo, static_cast<double>(lost),
         "stop monitor: " + std::to_string(lost - lost_reported_.load()) +
             " stop record(s) lost (the loop's queue was full; " + std::to_string(lost) +
             " in all): those stops are not judged",
         dds::Mode::kIdle);
    spdlog::warn("stop monitor: {} stop record(s) lost in all (queue full)", lost);
    lost_reported_ = lost;
  }
  send_margins();
  return n;
}

void StopMonitorService::handle(const StopItem& item) {
  if (item.kind == StopItem::Kind::kReset) {
    const std::string by(item.by);
    try {
      monitor_.reset(by);
      history_written(item.mode);
    } catch (const std::exception& e) {
      // The reset is in effect (the loop's predictor, the monitor's memory);
      // only the file is behind.
      history_failed(e.what(), item.mode);
    }
    ++reset_generation_;
    pending_.assign(pending_.size(), false);  // nothing of before the reset is sent any more
    pending_count_ = 0;
    post(dds::EventKind::kInfo, 0.0,
         "stop monitor: region margins reset to the learned model by " + by + " (logged in " +
             (file_.empty()     ? std::string("memory only")
              : history_behind_ ? "memory; " + file_ + " is behind"
                                : file_) +
             ")",
         item.mode);
    return;
  }
  const safety::StopRecord& r = item.record;
  safety::StopVerdict v;
  try {
    v = monitor_.record(r);
    history_written(item.mode);
  } catch (const std::invalid_argument& e) {
    spdlog::error("stop monitor: record refused: {}", e.what());
    return;
  } catch (const std::exception& e) {
    // The history could not be written; the stop is judged in memory all
    // the same, and a widened margin still goes to the loop.
    history_failed(e.what(), item.mode);
    v = monitor_.history().back().verdict;
  }
  ++stops_;
  post(dds::EventKind::kStopReport, r.observed_reach_m,
       "predicted reach " + metres(r.predicted_reach_m) + ", observed " +
           metres(r.observed_reach_m) + ", region " + std::to_string(r.region) + ", stop time " +
           seconds(r.stop_time_s) + " (predicted " + seconds(r.predicted_stop_time_s) + ")",
       item.mode);
  const auto widen = [&](int region) {
    if (!pending_[static_cast<std::size_t>(region)]) ++pending_count_;
    pending_[static_cast<std::size_t>(region)] = true;
  };
  if (v.late_stop) {
    ++late_stops_;
    post(dds::EventKind::kStopLate, v.stop_time_excess_s,
         "stop time " + seconds(r.stop_time_s) + " > predicted " +
             seconds(r.predicted_stop_time_s) + "; region " + std::to_string(v.region) +
             " stop-time margin widened to " + seconds(v.region_stop_time_margin_s),
         item.mode);
    widen(v.region);
  }
  if (v.short_stop) {
    ++short_stops_;
    post(dds::EventKind::kStopShort, v.shortfall_m,
         "observed " + metres(r.observed_reach_m) + " > predicted " + metres(r.predicted_reach_m) +
             " by " + mm(v.shortfall_m) + "; region " + std::to_string(v.region) +
             " margin widened to " + mm(v.region_margin_m),
         item.mode);
    widen(v.region);
  }
}

void StopMonitorService::history_failed(const std::string& why, dds::Mode mode) {
  ++history_errors_;
  history_behind_ = true;
  post(dds::EventKind::kStopHistoryError, static_cast<double>(history_errors_.load()),
       "not written, margins in effect from memory: " + why, mode);
  spdlog::error(
      "stop monitor: {}: the stop history is not written; the margins in effect are the "
      "monitor's in memory (a restart now would start from the file's older ones)",
      why);
}

void StopMonitorService::history_written(dds::Mode mode) {
  if (!history_behind_) return;
  history_behind_ = false;
  post(dds::EventKind::kInfo, 0.0, "stop monitor: " + file_ + " written again (up to date)", mode);
}

void StopMonitorService::send_margins() {
  if (pending_count_ == 0) return;
  const auto& m = monitor_.region_margins_m();
  const auto& t = monitor_.region_stop_time_margins_s();
  for (std::size_t r = 0; r < pending_.size(); ++r) {
    if (!pending_[r]) continue;
    // The loop's queue full: this region waits for the next poll (its
    // latest margins are sent then; nothing is lost).
    if (!channels_.margins.try_push({static_cast<int>(r), m[r], t[r], reset_generation_})) return;
    pending_[r] = false;
    --pending_count_;
  }
}

}  // namespace craned::daemon
