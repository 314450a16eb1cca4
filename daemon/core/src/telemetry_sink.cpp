#include "craned/daemon/telemetry_sink.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace craned::daemon {

namespace {

// One CSV value of each field type (the table's csv_precision for doubles;
// a double that is not meaningful, valid_if false, is nan).
void csv_value(std::string& out, const records::FieldInfo& f, double v, bool valid) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", f.csv_precision, valid ? v : std::nan(""));
  out += buf;
}
void csv_value(std::string& out, const records::FieldInfo&, std::uint64_t v, bool) {
  out += std::to_string(v);
}
void csv_value(std::string& out, const records::FieldInfo&, std::uint32_t v, bool) {
  out += std::to_string(v);
}
void csv_value(std::string& out, const records::FieldInfo&, bool v, bool) {
  out += v ? '1' : '0';
}
void csv_value(std::string& out, const records::FieldInfo&, safety::Mode v, bool) {
  out += safety::to_string(v);
}

}  // namespace

std::string csv_header() {
  std::string out;
  for (const records::FieldInfo& f : records::kCycleFields) {
    if (!out.empty()) out += ',';
    out += f.name;
  }
  return out;
}

std::string csv_row(const CycleRecord& r) {
  std::string out;
  out.reserve(512);
  bool first = true;
  records::for_each_field(r, [&](const records::FieldInfo& f, const auto& value, bool valid) {
    if (!first) out += ',';
    first = false;
    csv_value(out, f, value, valid);
  });
  return out;
}

std::string status_line(const CycleRecord& r) {
  char buf[256];
  char obstacle[32] = "none";
  if (r.obstacle_present) std::snprintf(obstacle, sizeof obstacle, "%.2f m", r.obstacle_distance_m);
  std::snprintf(buf, sizeof buf,
                "t=%6.2f s %-7s x=%6.3f m v=%+6.3f m/s theta=%+7.4f rad zone=%5.2f m "
                "obstacle=%s%s",
                r.t_s, safety::to_string(r.mode), r.x_m, r.v_mps, r.theta_rad, r.zone_length_m,
                obstacle, r.fault_flags != 0 ? " FAULT-INPUT" : "");
  return buf;
}

TelemetrySink::TelemetrySink(TelemetryQueue& queue, SummaryAccumulator summary,
                             const std::string& csv_path, std::chrono::milliseconds poll_interval)
    : queue_(queue), poll_(poll_interval), csv_path_(csv_path), summary_(std::move(summary)) {
  if (!csv_path.empty()) {
    csv_ = std::fopen(csv_path.c_str(), "w");
    if (csv_ == nullptr) {
      throw std::runtime_error(csv_path + ": cannot create the log: " + std::strerror(errno));
    }
    errno = 0;
    if (std::fprintf(csv_, "%s\n", csv_header().c_str()) < 0 || std::fflush(csv_) != 0) {
      const int err = errno;
      std::fclose(csv_);
      csv_ = nullptr;
      throw std::runtime_error(
          csv_path + ": cannot write the log: " + (err != 0 ? std::strerror(err) : "write failed"));
    }
  }
}

TelemetrySink::~TelemetrySink() {
  stop();
  if (csv_ != nullptr) std::fclose(csv_);
}

void TelemetrySink::csv_failed(const char* what, int err) {
  std::string message =
      csv_path_ + ": " + what + (err != 0 ? std::string(": ") + std::strerror(err) : "");
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!write_error_) write_error_ = message;
  }
  std::fclose(csv_);
  csv_ = nullptr;
}

std::optional<std::string> TelemetrySink::write_error() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return write_error_;
}

void TelemetrySink::start() {
  thread_ = std::thread([this] { main(); });
}

void TelemetrySink::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
  drain();
  if (csv_ != nullptr) {
    errno = 0;
    if (std::fflush(csv_) != 0 || std::ferror(csv_) != 0) {
      csv_failed("cannot write the log", errno);
      return;
    }
    errno = 0;
    const int closed = std::fclose(csv_);
    csv_ = nullptr;
    if (closed != 0) {
      const int err = errno;
      std::lock_guard<std::mutex> lock(mutex_);
      if (!write_error_) {
        write_error_ = csv_path_ + ": cannot close the log" +
                       (err != 0 ? std::string(": ") + std::strerror(err) : "");
      }
    }
  }
}

void TelemetrySink::drain() {
  CycleRecord r;
  while (queue_.try_pop(r)) {
    if (csv_ != nullptr) {
      errno = 0;
      if (std::fprintf(csv_, "%s\n", csv_row(r).c_str()) < 0 || std::ferror(csv_) != 0) {
        csv_failed("cannot write the log", errno);
      }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    summary_.add(r);
    latest_ = r;
  }
}

void TelemetrySink::main() {
  while (!stopping_) {
    drain();
    std::this_thread::sleep_for(poll_);
  }
}

std::optional<CycleRecord> TelemetrySink::latest() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

safety::ScenarioSummary TelemetrySink::summary() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return summary_.summary();
}

std::uint64_t TelemetrySink::records() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return summary_.records();
}

}  // namespace craned::daemon
