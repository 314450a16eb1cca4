#include "craned/safety/offline/stop_monitor.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "craned/json/json.hpp"

namespace craned::safety {
namespace {

using json::Json;
using json::number;

[[noreturn]] void bad(const std::string& file, const std::string& what) {
  throw std::runtime_error(file + ": " + what);
}

double field(const Json& j, const char* key, const std::string& file, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number())
    bad(file, where + "." + key + ": missing or not a number");
  const double v = j[key].get<double>();
  if (!std::isfinite(v)) bad(file, where + "." + key + ": not finite");
  return v;
}

std::vector<double> margins_of(const Json& j, const char* key, std::size_t n,
                               const std::string& file, const std::string& where) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != n) {
    bad(file, where + "." + key + ": must be an array of " + std::to_string(n) + " margins");
  }
  std::vector<double> m;
  for (const Json& v : j[key]) {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < 0.0) {
      bad(file, where + "." + key + ": every margin must be a finite number >= 0");
    }
    m.push_back(v.get<double>());
  }
  return m;
}

[[noreturn]] void io_error(const std::string& file, const char* what, int err) {
  bad(file, std::string(what) + ": " + std::strerror(err));
}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

Json margins_json(const std::vector<double>& m) {
  Json a = Json::array();
  for (double v : m) a.push_back(number(v));
  return a;
}

}  // namespace

std::string stop_history_temp_file(const std::string& file) {
  return file + ".tmp";
}

void write_durably(const std::string& file, const std::string& text) {
  const std::string tmp = stop_history_temp_file(file);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) io_error(tmp, "cannot be created", errno);
  const auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    io_error(tmp, what, err);
  };
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("cannot be written");
    done += static_cast<std::size_t>(n);
  }
  // The content on disk before the name points at it: a crash after the
  // rename finds the whole new file, never a torn one.
  if (::fsync(fd) != 0) fail("cannot be synced (fsync)");
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    io_error(tmp, "cannot be closed", err);
  }
  if (::rename(tmp.c_str(), file.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    io_error(file, "cannot be replaced (rename)", err);
  }
  // The rename itself on disk: the directory's entry.
  std::string dir = std::filesystem::path(file).parent_path().string();
  if (dir.empty()) dir = ".";
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) io_error(dir, "cannot be opened to sync the rename", errno);
  const int synced = ::fsync(dfd);
  const int err = errno;
  ::close(dfd);
  if (synced != 0) io_error(dir, "cannot be synced after the rename (fsync)", err);
}

StopHistory read_stop_history(const std::string& file) {
  std::ifstream in(file);
  if (!in) bad(file, "cannot be opened");
  std::stringstream text;
  text << in.rdbuf();
  Json j;
  try {
    j = Json::parse(text.str());
  } catch (const std::exception& e) {
    bad(file, std::string("not JSON: ") + e.what());
  }
  if (!j.is_object() || !j.contains("format") || !j["format"].is_number_integer() ||
      (j["format"] != 1 && j["format"] != 2)) {
    bad(file, "format: must be 1 or 2");
  }
  // Format 1: before the stop time was judged (no stop-time fields).
  const bool v1 = j["format"] == 1;
  if (!j.contains("model_sha256") || !j["model_sha256"].is_string()) {
    bad(file, "model_sha256: missing");
  }
  StopHistory h;
  h.model_sha256 = j["model_sha256"].get<std::string>();
  if (!j.contains("region_margin_m") || !j["region_margin_m"].is_array() ||
      j["region_margin_m"].empty()) {
    bad(file, "region_margin_m: must be a non-empty array");
  }
  const std::size_t regions = j["region_margin_m"].size();
  h.region_margin_m = margins_of(j, "region_margin_m", regions, file, "history");
  h.region_stop_time_margin_s =
      v1 ? std::vector<double>(regions, 0.0)
         : margins_of(j, "region_stop_time_margin_s", regions, file, "history");
  if (!j.contains("stops") || !j["stops"].is_array()) bad(file, "stops: must be an array");
  for (std::size_t i = 0; i < j["stops"].size(); ++i) {
    const Json& s = j["stops"][i];
    const std::string w = "stops[" + std::to_string(i) + "]";
    StopEntry e;
    e.record.decision_t_s = field(s, "t_s", file, w);
    e.record.v_mps = field(s, "v_mps", file, w);
    e.record.theta_rad = field(s, "theta_rad", file, w);
    e.record.theta_dot_radps = field(s, "theta_dot_radps", file, w);
    const double region = field(s, "region", file, w);
    if (region < 0 || region >= static_cast<double>(regions) || region != std::floor(region)) {
      bad(file, w + ".region: must be a region index in [0, " + std::to_string(regions) + ")");
    }
    e.record.region = static_cast<int>(region);
    e.record.predicted_reach_m = field(s, "predicted_reach_m", file, w);
    e.record.observed_reach_m = field(s, "observed_reach_m", file, w);
    e.record.stop_time_s = field(s, "stop_time_s", file, w);
    e.verdict.region = e.record.region;
    e.verdict.shortfall_m = field(s, "shortfall_m", file, w);
    e.verdict.short_stop = e.verdict.shortfall_m > 0.0;
    e.verdict.region_margin_m = field(s, "region_margin_m", file, w);
    // null in format 2: a format-1 stop written back (not judged on time).
    e.verdict.stop_time_judged =
        !v1 && !(s.contains("predicted_stop_time_s") && s["predicted_stop_time_s"].is_null());
    if (e.verdict.stop_time_judged) {
      e.record.predicted_stop_time_s = field(s, "predicted_stop_time_s", file, w);
      e.verdict.stop_time_excess_s = field(s, "stop_time_excess_s", file, w);
      e.verdict.late_stop = e.verdict.stop_time_excess_s > 0.0;
      e.verdict.region_stop_time_margin_s = field(s, "region_stop_time_margin_s", file, w);
    }
    h.stops.push_back(e);
  }
  if (!j.contains("resets") || !j["resets"].is_array()) bad(file, "resets: must be an array");
  for (std::size_t i = 0; i < j["resets"].size(); ++i) {
    const Json& r = j["resets"][i];
    const std::string w = "resets[" + std::to_string(i) + "]";
    if (!r.contains("wall_time") || !r["wall_time"].is_string() || !r.contains("by") ||
        !r["by"].is_string()) {
      bad(file, w + ": wall_time and by must be strings");
    }
    h.resets.push_back({r["wall_time"].get<std::string>(), r["by"].get<std::string>(),
                        margins_of(r, "region_margin_m", regions, file, w),
                        v1 ? std::vector<double>(regions, 0.0)
                           : margins_of(r, "region_stop_time_margin_s", regions, file, w)});
  }
  return h;
}

StopMonitor::StopMonitor(std::string file, std::string model_sha256, int regions,
                         double widen_extra_m, double widen_extra_s)
    : file_(std::move(file)),
      sha_(std::move(model_sha256)),
      extra_m_(widen_extra_m),
      extra_s_(widen_extra_s) {
  if (regions <= 0) throw std::invalid_argument("stop monitor: regions must be > 0");
  if (!std::isfinite(extra_m_) || extra_m_ < 0.0) {
    throw std::invalid_argument("stop monitor: widen_extra_m must be finite and >= 0");
  }
  if (!std::isfinite(extra_s_) || extra_s_ < 0.0) {
    throw std::invalid_argument("stop monitor: widen_extra_s must be finite and >= 0");
  }
  margins_.assign(static_cast<std::size_t>(regions), 0.0);
  time_margins_.assign(static_cast<std::size_t>(regions), 0.0);
  if (file_.empty()) return;
  // A temporary file left by a write that a crash interrupted before its
  // rename: possibly torn, never the history (the rename is the commit).
  std::error_code ec;
  const std::string tmp = stop_history_temp_file(file_);
  if (std::filesystem::exists(tmp, ec)) {
    if (!std::filesystem::remove(tmp, ec))
      bad(tmp, "a leftover temporary file cannot be removed: " + ec.message());
    leftover_removed_ = true;
  }
  if (!std::filesystem::exists(file_, ec)) return;
  StopHistory h = read_stop_history(file_);
  if (h.region_margin_m.size() != margins_.size()) {
    bad(file_, "region_margin_m: has " + std::to_string(h.region_margin_m.size()) +
                   " regions, the model has " + std::to_string(margins_.size()));
  }
  other_model_ = h.model_sha256 != sha_;
  if (!other_model_) {
    margins_ = std::move(h.region_margin_m);
    time_margins_ = std::move(h.region_stop_time_margin_s);
  }
  stops_ = std::move(h.stops);
  resets_ = std::move(h.resets);
}

StopVerdict StopMonitor::record(const StopRecord& stop) {
  const double values[] = {stop.decision_t_s,      stop.v_mps,
                           stop.theta_rad,         stop.theta_dot_radps,
                           stop.predicted_reach_m, stop.observed_reach_m,
                           stop.stop_time_s,       stop.predicted_stop_time_s};
  for (double v : values) {
    if (!std::isfinite(v))
      throw std::invalid_argument("stop monitor: a stop record value is not finite");
  }
  if (stop.region < 0 || stop.region >= static_cast<int>(margins_.size())) {
    throw std::invalid_argument("stop monitor: region " + std::to_string(stop.region) +
                                " outside [0, " + std::to_string(margins_.size()) + ")");
  }
  StopVerdict v;
  v.region = stop.region;
  v.shortfall_m = stop.observed_reach_m - stop.predicted_reach_m;
  v.short_stop = v.shortfall_m > 0.0;
  double& m = margins_[static_cast<std::size_t>(stop.region)];
  // predicted_reach_m already contains the region's margin at the decision:
  // raise it by what was missing plus the extra (never lower it).
  if (v.short_stop) m += v.shortfall_m + extra_m_;
  v.region_margin_m = m;
  // The same for the stop time (predicted_stop_time_s includes the region's
  // stop-time margin at the decision).
  v.stop_time_excess_s = stop.stop_time_s - stop.predicted_stop_time_s;
  v.late_stop = v.stop_time_excess_s > 0.0;
  double& tm = time_margins_[static_cast<std::size_t>(stop.region)];
  if (v.late_stop) tm += v.stop_time_excess_s + extra_s_;
  v.region_stop_time_margin_s = tm;
  stops_.push_back({stop, v});
  write();
  return v;
}

void StopMonitor::reset(const std::string& by) {
  resets_.push_back({utc_now(), by, margins_, time_margins_});
  for (double& m : margins_) m = 0.0;
  for (double& m : time_margins_) m = 0.0;
  write();
}

void StopMonitor::write() const {
  if (file_.empty()) return;  // kept in memory only
  Json j;
  j["format"] = 2;
  j["model_sha256"] = sha_;
  j["region_margin_m"] = margins_json(margins_);
  j["region_stop_time_margin_s"] = margins_json(time_margins_);
  Json stops = Json::array();
  for (const StopEntry& e : stops_) {
    Json s;
    s["t_s"] = number(e.record.decision_t_s);
    s["v_mps"] = number(e.record.v_mps);
    s["theta_rad"] = number(e.record.theta_rad);
    s["theta_dot_radps"] = number(e.record.theta_dot_radps);
    s["region"] = e.record.region;
    s["predicted_reach_m"] = number(e.record.predicted_reach_m);
    s["observed_reach_m"] = number(e.record.observed_reach_m);
    s["stop_time_s"] = number(e.record.stop_time_s);
    s["short"] = e.verdict.short_stop;
    s["shortfall_m"] = number(e.verdict.shortfall_m);
    s["region_margin_m"] = number(e.verdict.region_margin_m);
    const bool judged = e.verdict.stop_time_judged;
    s["predicted_stop_time_s"] = judged ? number(e.record.predicted_stop_time_s) : Json(nullptr);
    s["late"] = e.verdict.late_stop;
    s["stop_time_excess_s"] = judged ? number(e.verdict.stop_time_excess_s) : Json(nullptr);
    s["region_stop_time_margin_s"] = number(e.verdict.region_stop_time_margin_s);
    stops.push_back(s);
  }
  j["stops"] = stops;
  Json resets = Json::array();
  for (const ResetEntry& r : resets_) {
    resets.push_back({{"wall_time", r.wall_time},
                      {"by", r.by},
                      {"region_margin_m", margins_json(r.region_margin_m)},
                      {"region_stop_time_margin_s", margins_json(r.region_stop_time_margin_s)}});
  }
  j["resets"] = resets;
  write_durably(file_, json::dump(j) + "\n");
}

}  // namespace craned::safety
