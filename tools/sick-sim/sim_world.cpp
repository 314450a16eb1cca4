// Ray casting and LMDscandata encoding for sick-sim. See sim_world.hpp.
#include "sim_world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

namespace craned::sicksim {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

/// Distance along the ray p + t*d (|d| = 1) to the circle, or +inf.
double hit_circle(double px, double py, double dx, double dy, double cx, double cy, double r) {
  const double ox = px - cx, oy = py - cy;
  const double b = ox * dx + oy * dy;
  const double c = ox * ox + oy * oy - r * r;
  const double disc = b * b - c;
  if (disc < 0.0) return std::numeric_limits<double>::infinity();
  const double sq = std::sqrt(disc);
  const double t0 = -b - sq;
  if (t0 > 0.0) return t0;
  const double t1 = -b + sq;  // the scanner is inside the circle
  return t1 > 0.0 ? t1 : std::numeric_limits<double>::infinity();
}

/// Distance along the ray p + t*d to the axis-aligned box, or +inf (slab
/// method; from inside the box: to where the ray leaves it).
double hit_box(double px, double py, double dx, double dy, double x0, double x1, double y0,
               double y1) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double t_near = -kInf, t_far = kInf;
  const double p[2] = {px, py}, d[2] = {dx, dy}, lo[2] = {x0, y0}, hi[2] = {x1, y1};
  for (int k = 0; k < 2; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (p[k] < lo[k] || p[k] > hi[k]) return kInf;
      continue;
    }
    double a = (lo[k] - p[k]) / d[k], b = (hi[k] - p[k]) / d[k];
    if (a > b) std::swap(a, b);
    t_near = std::max(t_near, a);
    t_far = std::min(t_far, b);
  }
  if (t_near > t_far) return kInf;
  if (t_near > 0.0) return t_near;
  return t_far > 0.0 ? t_far : kInf;
}

void append_hex(std::string& s, std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, " %X", v);
  s += buf;
}

/// Start angle of the first beam in the telegram's convention (1/10000 deg,
/// the scanner's x axis at +90 deg, as on an LMS1xx).
std::int32_t start_angle_e4(const ScannerModel& s) {
  return static_cast<std::int32_t>(std::lround((90.0 - s.fov_deg / 2.0) * 1e4));
}

}  // namespace

int ScannerModel::beams() const {
  return static_cast<int>(std::lround(fov_deg / resolution_deg)) + 1;
}

std::vector<std::uint32_t> simulate_ranges_mm(const World& world, std::uint64_t index,
                                              std::mt19937& rng) {
  const ScannerModel& s = world.scanner;
  const double t = static_cast<double>(index) / s.frequency_hz;
  std::normal_distribution<double> noise(0.0, s.noise_m > 0.0 ? s.noise_m : 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int n = s.beams();
  const double start_rad = (-s.fov_deg / 2.0) * kDegToRad;  // in the scanner frame
  std::vector<std::uint32_t> out(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    const double a = s.yaw_rad + start_rad + i * s.resolution_deg * kDegToRad;
    const double dx = std::cos(a), dy = std::sin(a);
    double best = std::numeric_limits<double>::infinity();
    for (const Circle& c : world.circles) {
      if (t < c.appear_s || t >= c.disappear_s) continue;
      best = std::min(best, hit_circle(s.x_m, s.y_m, dx, dy, c.x_m + c.vx_mps * t,
                                       c.y_m + c.vy_mps * t, c.radius_m));
    }
    for (const Box& b : world.boxes) {
      if (t < b.appear_s || t >= b.disappear_s) continue;
      const double cx = b.x_m + b.vx_mps * (t - b.appear_s);
      const double cy = b.y_m + b.vy_mps * (t - b.appear_s);
      best = std::min(best, hit_box(s.x_m, s.y_m, dx, dy, cx - b.length_m / 2, cx + b.length_m / 2,
                                    cy - b.width_m / 2, cy + b.width_m / 2));
    }
    if (world.has_hall) {
      const Hall& h = world.hall;
      best = std::min(best, hit_box(s.x_m, s.y_m, dx, dy, h.x_min_m, h.x_max_m, h.y_min_m,
                                    h.y_max_m));
    }
    if (!(best <= s.range_max_m)) continue;  // no echo
    if (s.missing_probability > 0.0 && uniform(rng) < s.missing_probability) continue;
    if (s.noise_m > 0.0) best += noise(rng);
    const long mm = std::lround(best * 1000.0);
    out[static_cast<std::size_t>(i)] = mm < 1 ? 1u : static_cast<std::uint32_t>(mm);
  }
  return out;
}

std::string encode_scandata(const World& world, const std::vector<std::uint32_t>& ranges_mm,
                            std::uint32_t telegram_counter, std::uint32_t scan_counter,
                            std::uint32_t time_us, const TelegramFaults& faults, const char* type) {
  const ScannerModel& s = world.scanner;
  std::string t;
  t.reserve(64 + ranges_mm.size() * 10);
  t += type;
  t += " LMDscandata 1 1 89A27F 0";  // version, device number, serial, status word 1
  t += faults.bad_status ? " 1" : " 0";
  append_hex(t, telegram_counter);
  append_hex(t, scan_counter);
  append_hex(t, time_us);
  append_hex(t, time_us + 150);  // time of transmission
  t += " 0 0 0 0 0";             // inputs, outputs, reserved
  append_hex(t, static_cast<std::uint32_t>(std::lround(s.frequency_hz * 100.0)));
  // measurement frequency (100 Hz units): shots per second over a full turn
  append_hex(t, static_cast<std::uint32_t>(
                    std::lround(s.frequency_hz * 360.0 / s.resolution_deg / 100.0)));
  t += " 0 1";  // encoders, 16-bit channels

  const auto channel = [&](const char* name, bool distance) {
    t += ' ';
    t += name;
    t += " 3F800000 00000000";  // scale 1.0, offset 0
    append_hex(t, static_cast<std::uint32_t>(start_angle_e4(s)));
    append_hex(t, static_cast<std::uint32_t>(std::lround(s.resolution_deg * 1e4)));
    append_hex(t, static_cast<std::uint32_t>(static_cast<int>(ranges_mm.size()) +
                                             (distance ? faults.count_error : 0)));
    for (const std::uint32_t mm : ranges_mm) append_hex(t, distance ? mm : (mm == 0 ? 0u : 200u));
  };
  channel("DIST1", true);
  if (s.rssi) {
    t += " 1";  // one 8-bit channel
    channel("RSSI1", false);
  } else {
    t += " 0";
  }
  t += " 0 0 0 0 0";  // position, name, comment, time, event: none
  return t;
}

}  // namespace craned::sicksim
