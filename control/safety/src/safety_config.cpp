#include "craned/safety/safety_config.hpp"

namespace craned::safety {

using config::MapReader;
using config::Range;

const char* to_string(PredictorKind k) {
  return k == PredictorKind::kState ? "state" : "velocity";
}

std::string folder_of(const std::string& file) {
  const std::size_t slash = file.find_last_of('/');
  return slash == std::string::npos ? "" : file.substr(0, slash);
}

std::string resolve_path(const std::string& base_dir, const std::string& path) {
  if (path.empty() || path.front() == '/' || base_dir.empty()) return path;
  return base_dir + "/" + path;
}

SafeDistanceSettings read_safe_distance_settings(MapReader& r, const std::string& base_dir) {
  SafeDistanceSettings s;
  s.model = r.choice("model", {"velocity", "state"}) == "state" ? PredictorKind::kState
                                                                : PredictorKind::kVelocity;
  const std::string file = r.string("file");
  if (file.empty()) r.fail("file", "must name the learned model file");
  s.file = resolve_path(base_dir, file);
  s.payload_width_m = r.number("payload_width_m", Range::open_closed(0.0, 100.0));
  s.payload_height_m = r.number("payload_height_m", Range::open_closed(0.0, 100.0));
  s.expansion_k = r.number("expansion_k", Range::closed(0.0, 10.0));
  s.sensor_latency_s = r.number("sensor_latency_s", Range::closed(0.0, 1.0));
  if (r.has("envelope_speed_tolerance_mps")) {
    s.envelope_speed_tolerance_mps =
        r.number("envelope_speed_tolerance_mps", Range::closed(0.0, 0.05));
  }
  if (r.has("tracker")) {
    MapReader t = r.map("tracker");
    TrackerSettings& k = s.tracker;
    k.alpha = t.number_or("alpha", k.alpha, Range::open_closed(0.0, 1.0));
    k.beta = t.number_or("beta", k.beta, {0.0, 2.0, true, true});
    k.gate_m = t.number_or("gate_m", k.gate_m, Range::positive());
    k.reacquire_count =
        static_cast<int>(t.integer_or("reacquire_count", k.reacquire_count, 1, 100));
    k.coast_time_s = t.number_or("coast_time_s", k.coast_time_s, Range::positive());
    k.max_speed_mps = t.number_or("max_speed_mps", k.max_speed_mps, Range::positive());
    k.range_noise_m = t.number_or("range_noise_m", k.range_noise_m, Range::closed(0.0, 1.0));
    k.velocity_significance =
        t.number_or("velocity_significance", k.velocity_significance, Range::closed(0.0, 100.0));
    k.min_velocity_interval_s =
        t.number_or("min_velocity_interval_s", k.min_velocity_interval_s, Range::closed(0.0, 1.0));
    if (k.coast_time_s <= s.sensor_latency_s) {
      t.fail("coast_time_s",
             "must exceed safe_distance.sensor_latency_s = " + std::to_string(s.sensor_latency_s) +
                 " s, or every track is dropped");
    }
    t.finish();
  } else if (s.tracker.coast_time_s <= s.sensor_latency_s) {
    r.fail("sensor_latency_s",
           "must be below the tracker's coast_time_s (default 0.25 s); set tracker.coast_time_s");
  }
  r.finish();
  return s;
}

void read_supervisor_settings(MapReader& r, SupervisorSettings& sup, RestCriterion& rest) {
  sup.auto_resume = r.boolean("auto_resume");
  sup.clear_hysteresis_m = r.number("clear_hysteresis_m", Range::non_negative());
  sup.clear_time_s = r.number("clear_time_s", Range::non_negative());
  rest.velocity_mps = r.number_or("rest_velocity_mps", rest.velocity_mps, Range::positive());
  rest.swing_rad = r.number_or("rest_swing_rad", rest.swing_rad, Range::positive());
  r.finish();
}

SafetySettings read_safety_settings(MapReader& root, const std::string& base_dir) {
  SafetySettings s;
  MapReader sd = root.map("safe_distance");
  s.safe_distance = read_safe_distance_settings(sd, base_dir);
  MapReader sup = root.map("supervisor");
  read_supervisor_settings(sup, s.supervisor, s.rest);
  return s;
}

}  // namespace craned::safety
