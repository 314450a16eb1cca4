// The scanner and the LMDscandata encoding of sick-sim. See sim_world.hpp.
#include "sim_world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/scanner_mount.hpp"
#include "craned/drivers/sim/world.hpp"

namespace craned::sicksim {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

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

double ScannerModel::beam_angle_rad(int i) const {
  return yaw_rad + (-fov_deg / 2.0) * kDegToRad + i * resolution_deg * kDegToRad;
}

double scan_time_s(const World& world, std::uint64_t index) {
  return static_cast<double>(index) / world.scanner.frequency_hz;
}

std::vector<std::uint32_t> simulate_ranges_mm(const World& world, std::uint64_t index,
                                              std::mt19937& rng) {
  const ScannerModel& s = world.scanner;
  const double t = scan_time_s(world, index);
  std::normal_distribution<double> noise(0.0, s.noise_m > 0.0 ? s.noise_m : 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int n = s.beams();
  std::vector<std::uint32_t> out(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    double best = world.layout.cast_ray(s.x_m, s.y_m, s.beam_angle_rad(i), t);
    if (!(best <= s.range_max_m)) continue;  // no echo
    if (s.missing_probability > 0.0 && uniform(rng) < s.missing_probability) continue;
    if (s.noise_m > 0.0) best += noise(rng);
    const long mm = std::lround(best * 1000.0);
    out[static_cast<std::size_t>(i)] = mm < 1 ? 1u : static_cast<std::uint32_t>(mm);
  }
  return out;
}

World load_world_file(const std::string& file) {
  using config::MapReader;
  using config::Range;
  World world;
  MapReader root = MapReader::from_file(file);
  if (root.has("scanner")) {
    MapReader s = root.map("scanner");
    auto& m = world.scanner;
    m.x_m = s.number_or("x_m", m.x_m, Range::closed(-1e4, 1e4));
    m.y_m = s.number_or("y_m", m.y_m, Range::closed(-1e4, 1e4));
    m.yaw_rad = s.number_or("yaw_deg", 0.0, Range::closed(-360, 360)) * kDegToRad;
    m.frequency_hz = s.number_or("frequency_hz", m.frequency_hz, Range::open_closed(0, 100));
    m.resolution_deg = s.number_or("resolution_deg", m.resolution_deg, Range::open_closed(0, 10));
    m.fov_deg = s.number_or("fov_deg", m.fov_deg, Range::open_closed(0, 360));
    m.range_max_m = s.number_or("range_max_m", m.range_max_m, Range::positive());
    m.noise_m = s.number_or("noise_m", m.noise_m, Range::non_negative());
    m.missing_probability =
        s.number_or("missing_probability", m.missing_probability, Range::closed(0, 1));
    m.rssi = s.boolean_or("rssi", m.rssi);
    s.finish();
  }
  if (root.has("obstacles")) {
    root.fail("obstacles",
              "the obstacles are in world.obstacles, in craned's one world schema "
              "(craned/world/world_layout.hpp): a circle of radius r at (x, y) is "
              "{shape: circle, x_m: x, y_m: y, width_m: 2 r}");
  }
  if (root.has("world")) {
    MapReader w = root.map("world");
    world.layout = world::read_world_layout(w);
    w.finish();
  }
  root.finish();
  return world;
}

CranedWorld add_craned_world(const std::string& file, World& world) {
  using config::MapReader;
  CranedWorld out;
  MapReader root = MapReader::from_file(file);
  MapReader w = root.map("world");
  const drivers::sim::SimWorldConfig c = drivers::sim::read_sim_world_config(w);
  for (const world::Obstacle& o : c.obstacles) world.layout.obstacles.push_back(o);
  if (c.has_hall) {
    if (world.layout.has_hall) root.fail("world", "a second hall: the world already has one");
    world.layout.has_hall = true;
    world.layout.hall = c.hall;
  }
  out.trolley_x0_m = c.initial_state[kX];
  if (root.has("drivers")) {
    MapReader d = root.map("drivers");
    if (d.has("range_scanners")) {
      // The scanner this tool stands in for: the first sick_cola entry of
      // drivers.range_scanners (else the first entry).
      std::vector<MapReader> entries = d.maps("range_scanners");
      MapReader* chosen = nullptr;
      for (MapReader& e : entries) {
        if (e.has("type") && e.node("type").IsScalar() && e.node("type").Scalar() == "sick_cola") {
          chosen = &e;
          break;
        }
      }
      if (chosen == nullptr && !entries.empty()) chosen = &entries.front();
      if (chosen != nullptr && chosen->has("mount")) {
        MapReader m = chosen->map("mount");
        const drivers::ScannerMount mount = drivers::read_scanner_mount(m);
        world.scanner.x_m = mount.x_offset_m;
        world.scanner.y_m = mount.y_offset_m;
        world.scanner.yaw_rad = mount.yaw_rad;
        out.has_mount = true;
      }
    }
  }
  return out;
}

std::string encode_scandata(const World& world, const std::vector<std::uint32_t>& ranges_mm,
                            std::uint32_t telegram_counter, std::uint32_t scan_counter,
                            std::uint32_t time_us, const TelegramFaults& faults, const char* type) {
  const ScannerModel& s = world.scanner;
  TelegramGeometry g;
  g.start_angle_e4 = start_angle_e4(s);
  g.step_e4 = static_cast<std::uint32_t>(std::lround(s.resolution_deg * 1e4));
  g.frequency_hz = s.frequency_hz;
  g.rssi = s.rssi;
  return encode_scandata(g, ranges_mm, telegram_counter, scan_counter, time_us, faults, type);
}

std::string encode_scandata(const TelegramGeometry& s, const std::vector<std::uint32_t>& ranges_mm,
                            std::uint32_t telegram_counter, std::uint32_t scan_counter,
                            std::uint32_t time_us, const TelegramFaults& faults, const char* type) {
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
  append_hex(t, static_cast<std::uint32_t>(std::lround(
                    s.frequency_hz * 360.0 / (static_cast<double>(s.step_e4) * 1e-4) / 100.0)));
  t += " 0 1";  // encoders, 16-bit channels

  const auto channel = [&](const char* name, bool distance) {
    t += ' ';
    t += name;
    t += " 3F800000 00000000";  // scale 1.0, offset 0
    append_hex(t, static_cast<std::uint32_t>(s.start_angle_e4));
    append_hex(t, s.step_e4);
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
