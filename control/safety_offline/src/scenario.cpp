#include "craned/safety/offline/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include "craned/controllers/crane_file.hpp"
#include "craned/controllers/factory.hpp"
#include "craned/model/plant.hpp"
#include "craned/safety/offline/learned_model_io.hpp"
#include "craned/safety/safety_cycle.hpp"

namespace craned::safety {

using config::MapReader;
using config::Range;

namespace {
// Clearance, swing and collisions are observed this many times per period.
constexpr int kObservationsPerPeriod = 10;

// A number in the trace CSV (nan when not finite).
std::string csv_number(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}
}  // namespace

double lane_half_width_m(const ScenarioSpec& spec) {
  const SafeDistanceSettings& z = spec.safety.safe_distance;
  return 0.5 * z.payload_height_m * (1.0 + z.expansion_k);
}

ScenarioSpec load_scenario(const std::string& file) {
  MapReader root = MapReader::from_file(file);
  const std::string base = folder_of(file);
  ScenarioSpec s;
  s.file = file;
  {
    MapReader r = root.map("scenario");
    s.name = r.string("name");
    s.crane_config = read_crane_file_reference(r, "crane_config", base, root).file;
    s.normal_kind = r.choice("normal", {"fast", "mpc", "ua"});
    s.braking_kind = r.choice("braking", {"optimal", "paper", "ua"});
    s.initial_position_m = r.number("initial_position_m", Range::closed(-1e3, 1e3));
    s.target_m = r.number("target_m", Range::closed(-1e3, 1e3));
    s.goto_time_s = r.number_or("goto_time_s", 0.0, Range::non_negative());
    s.duration_s = r.number("duration_s", Range::open_closed(0.0, 3600.0));
    if (r.has("obstacles")) {
      r.fail("obstacles",
             "the obstacles are in the world: section now (world.obstacles, the "
             "schema of craned/world/world_layout.hpp: shape, centre x_m = face + "
             "length_m / 2, y_m, width_m, length_m, vx_mps, appear_s, moves_until_s)");
    }
    if (r.has("sensor")) {
      MapReader n = r.map("sensor");
      s.sensor_noise_m = n.number_or("noise_m", 0.0, Range::non_negative());
      s.sensor_seed = static_cast<std::uint64_t>(n.integer_or("seed", 1, 0, INT64_MAX));
      s.sensor_latency_s = n.number_or("latency_s", 0.0, Range::closed(0.0, 1.0));
      n.finish();
    }
    r.finish();
  }
  if (root.has("world")) {
    MapReader w = root.map("world");
    s.world = world::read_world_layout(w);
    w.finish();  // tick_s, history_s, initial_state are the sim drivers', not the scenario's
  }
  s.safety = read_safety_settings(root, base);
  root.finish();
  return s;
}

ScenarioResult run_scenario(const ScenarioSpec& spec, const CraneParams& crane,
                            std::shared_ptr<const ControllersConfig> controllers,
                            const LearnedModel& model) {
  SafetyCycle cycle(crane, std::move(controllers), spec.normal_kind, spec.braking_kind, spec.safety,
                    model);
  DrivenPlant plant(crane);  // the crane with its drive: out.force_n is the command
  const double T = crane.period_s;
  const double l = crane.rope_length_m;
  const double half_width = 0.5 * spec.safety.safe_distance.payload_width_m *
                            (1.0 + spec.safety.safe_distance.expansion_k);
  const int lag = static_cast<int>(std::lround(spec.sensor_latency_s / T));
  const int steps = static_cast<int>(std::ceil(spec.duration_s / T - 1e-9));
  std::mt19937_64 rng(spec.sensor_seed);
  std::normal_distribution<double> noise(0.0, 1.0);

  // The ideal lidar: the nearest face in the payload's lane ahead of the trolley at time t
  // (NaN: none).
  const double lane = lane_half_width_m(spec);
  auto nearest_face = [&](double t, double x) {
    return spec.world.nearest_face_ahead(x, t, lane, kScenarioTimeTolerance_s);
  };
  auto nearest_face_behind = [&](double t, double x) {
    return spec.world.nearest_face_behind(x, t, lane, kScenarioTimeTolerance_s);
  };

  ScenarioResult result;
  result.trace.reserve(static_cast<std::size_t>(steps) + 1);
  ScenarioSummary& sum = result.summary;
  State s = make_state(spec.initial_position_m, 0.0, 0.0, 0.0);
  plant.reset(s);
  bool braking = false, stopped = false;
  double brake_t = 0.0;

  auto observe = [&](double t, const State& st) {
    sum.max_swing_rad = std::max(sum.max_swing_rad, std::abs(st[kTheta]));
    if (braking && !stopped)
      sum.max_swing_braking_rad = std::max(sum.max_swing_braking_rad, std::abs(st[kTheta]));
    const double payload_x = st[kX] + l * std::sin(st[kTheta]);
    for (const world::Obstacle& o : spec.world.obstacles) {
      if (world::WorldLayout::in_lane_ahead(o, st[kX], t, lane, kScenarioTimeTolerance_s)) {
        sum.min_clearance_m =
            std::min(sum.min_clearance_m, o.x_near_at(t) - (payload_x + half_width));
      }
      if (world::WorldLayout::in_lane_behind(o, st[kX], t, lane, kScenarioTimeTolerance_s)) {
        sum.min_clearance_m =
            std::min(sum.min_clearance_m, (payload_x - half_width) - o.x_far_at(t));
      }
    }
  };

  for (int k = 0; k <= steps; ++k) {
    const double t = k * T;
    CycleInput in;
    in.t_s = t;
    in.state = s;
    // The lidar: what was there `lag` periods ago, measured from where the trolley was.
    const int km = std::max(0, k - lag);
    const double tm = km * T;
    const double xm = km < k ? result.trace[static_cast<std::size_t>(km)].state[kX] : s[kX];
    // The scenario's ideal sensor covers both corridors: side 0 towards +x
    // (the nearest near face ahead), side 1 towards -x (the nearest far face
    // behind), each distance along its own direction.
    in.covered = {true, true};
    const double faces[kSides] = {nearest_face(tm, xm), nearest_face_behind(tm, xm)};
    for (int side = 0; side < kSides; ++side) {
      const double face = faces[side];
      if (std::isnan(face)) continue;
      ObstacleMeasurement& m = in.obstacles[static_cast<std::size_t>(side)];
      m.present = true;
      m.distance_m = (side == 0 ? face - xm : xm - face) + spec.sensor_noise_m * noise(rng);
      m.stamp_s = tm;
      m.trolley_x_m = xm;
    }
    if (std::abs(t - spec.goto_time_s) < 0.5 * T) {
      in.commands.go_to = true;
      in.commands.target_m = spec.target_m;
    }
    const CycleOutput out = cycle.step(in);
    for (const Event& e : out.events) {
      result.events.push_back(e);
      if (e.type == EventType::kUnavoidable) {
        if (sum.unavoidable_events++ == 0) sum.impact_speed_mps = e.value;
      }
    }
    if (out.braking_started && !braking) {
      braking = true;
      brake_t = t;
      sum.brake_time_s = t;
      sum.brake_velocity_mps = s[kV];
      sum.zone_length_m = out.zone_length_m;
    }
    if (braking && !stopped && spec.safety.rest.at_rest(crane, s) && t > brake_t) {
      stopped = true;
      sum.stop_time_s = t - brake_t;
      sum.stop_position_m = s[kX];
    }

    TraceRow row;
    row.t_s = t;
    row.state = s;
    row.force_n = out.force_n;
    row.mode = out.mode;
    row.zone_length_m = out.zone_length_m;
    row.x_d_m = out.x_d_m;
    row.obstacle_present = out.obstacle_present;
    row.obstacle_distance_m = out.obstacle_distance_m;
    row.obstacle_velocity_mps = out.obstacle_velocity_mps;
    const double true_face = nearest_face(t, s[kX]);
    row.true_distance_m = std::isnan(true_face) ? true_face : true_face - s[kX];
    row.v_rel_mps = out.v_rel_mps;
    row.payload_front_m = s[kX] + l * std::sin(s[kTheta]) + half_width;
    result.trace.push_back(row);
    sum.final_mode = out.mode;
    if (k == steps) break;

    observe(t, s);
    for (int j = 1; j <= kObservationsPerPeriod; ++j) {
      plant.advance(out.force_n, T / kObservationsPerPeriod);
      s = plant.state();
      observe(t + j * T / kObservationsPerPeriod, s);
    }
  }
  if (braking && !stopped) sum.stop_position_m = s[kX];
  sum.collision = sum.min_clearance_m < 0.0;
  return result;
}

ScenarioResult run_scenario(const ScenarioSpec& spec) {
  const CraneFile crane = load_crane_file(spec.crane_config);
  const ModelFingerprints expected = SafetyCycle::expected_fingerprints(
      crane.crane, *crane.controllers, spec.normal_kind, spec.braking_kind);
  const LearnedModel model =
      load_checked_model(spec.safety.safe_distance.file, crane.crane, expected);
  return run_scenario(spec, crane.crane, crane.controllers, model);
}

json::Json summary_object(const ScenarioSummary& s) {
  using json::number;
  json::Json j;
  j["brake_time_s"] = number(s.brake_time_s);
  j["brake_velocity_mps"] = number(s.brake_velocity_mps);
  j["zone_length_m"] = number(s.zone_length_m);
  j["stop_position_m"] = number(s.stop_position_m);
  j["min_clearance_m"] = number(s.min_clearance_m);
  j["collision"] = s.collision;
  j["max_swing_rad"] = number(s.max_swing_rad);
  j["max_swing_braking_rad"] = number(s.max_swing_braking_rad);
  j["stop_time_s"] = number(s.stop_time_s);
  return j;
}

std::string summary_json(const ScenarioSummary& s) {
  return json::dump(summary_object(s));
}

std::string trace_csv(const ScenarioResult& r) {
  std::ostringstream os;
  os << "t_s,x_m,v_mps,theta_rad,theta_dot_radps,force_n,mode,zone_length_m,x_d_m,"
        "obstacle_distance_m,obstacle_velocity_mps,true_distance_m,v_rel_mps,payload_front_m\n";
  char buf[512];
  for (const TraceRow& row : r.trace) {
    std::snprintf(buf, sizeof buf,
                  "%.3f,%.6f,%.6f,%.6f,%.6f,%.4f,%s,%.6f,%.6f,%s,%s,%s,%.6f,%.6f\n", row.t_s,
                  row.state[kX], row.state[kV], row.state[kTheta], row.state[kThetaDot],
                  row.force_n, to_string(row.mode), row.zone_length_m, row.x_d_m,
                  row.obstacle_present ? csv_number(row.obstacle_distance_m).c_str() : "nan",
                  row.obstacle_present ? csv_number(row.obstacle_velocity_mps).c_str() : "nan",
                  std::isnan(row.true_distance_m) ? "nan" : csv_number(row.true_distance_m).c_str(),
                  row.v_rel_mps, row.payload_front_m);
    os << buf;
  }
  return os.str();
}

}  // namespace craned::safety
