#include "craned/daemon/run_summary.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "craned/version/version.hpp"

namespace craned::daemon {
SummaryAccumulator::SummaryAccumulator(const CraneParams& crane,
                                       const safety::SafetySettings& safety,
                                       const drivers::sim::SimWorldConfig* world,
                                       double corridor_half_width_m)
    : crane_(crane),
      rest_(safety.rest),
      half_width_m_(0.5 * safety.safe_distance.payload_width_m *
                    (1.0 + safety.safe_distance.expansion_k)),
      corridor_half_width_m_(corridor_half_width_m) {
  if (world != nullptr) world_ = *world;
}

double SummaryAccumulator::nearest_face(double t_s, double x_m) const {
  return world_->nearest_face_ahead(x_m, t_s, corridor_half_width_m_);
}

void SummaryAccumulator::add(const CycleRecord& r) {
  ++records_;
  const bool truth = r.has_truth;
  const State s =
      truth ? make_state(r.true_x_m, r.true_v_mps, r.true_theta_rad, r.true_theta_dot_radps)
            : make_state(r.x_m, r.v_mps, r.theta_rad, r.theta_dot_radps);
  last_x_ = s(kX);
  s_.final_mode = r.mode;

  if (r.braking_started && !braking_) {
    braking_ = true;
    brake_t_ = r.t_s;
    s_.brake_time_s = r.t_s;
    s_.brake_velocity_mps = s(kV);
    s_.zone_length_m = r.zone_length_m;
  }
  if (braking_ && !stopped_ && rest_.at_rest(crane_, s) && r.t_s > brake_t_) {
    stopped_ = true;
    s_.stop_time_s = r.t_s - brake_t_;
    s_.stop_position_m = s(kX);
  }

  const double theta = std::abs(s(kTheta));
  s_.max_swing_rad = std::max(s_.max_swing_rad, theta);
  if (braking_ && !stopped_) s_.max_swing_braking_rad = std::max(s_.max_swing_braking_rad, theta);

  const double front = s(kX) + crane_.rope_length_m * std::sin(s(kTheta)) + half_width_m_;
  double face = std::numeric_limits<double>::quiet_NaN();
  if (world_) {
    face = nearest_face(r.world_t_s, s(kX));
  } else if (r.obstacle_present) {
    face = r.x_m + r.obstacle_distance_m;
  }
  if (!std::isnan(face)) s_.min_clearance_m = std::min(s_.min_clearance_m, face - front);
}

safety::ScenarioSummary SummaryAccumulator::summary() const {
  safety::ScenarioSummary out = s_;
  if (braking_ && !stopped_) out.stop_position_m = last_x_;
  out.collision = out.min_clearance_m < 0.0;
  return out;
}

std::string summary_json(const safety::ScenarioSummary& s, const LoopTiming& t) {
  json::Json j = safety::summary_object(s);  // {"brake_time_s": ..., "stop_time_s": ...}
  auto hist = [](const LatencyHistogram* h, double p) {
    return h == nullptr ? 0.0 : (p > 1.0 ? h->max_us() : h->percentile_us(p));
  };
  j["cycles"] = t.cycles;
  j["overruns"] = t.overruns;
  j["latency_us_p50"] = json::number(hist(t.latency, 0.5));
  j["latency_us_p99"] = json::number(hist(t.latency, 0.99));
  j["latency_us_max"] = json::number(hist(t.latency, 2.0));
  j["exec_us_p50"] = json::number(hist(t.exec, 0.5));
  j["exec_us_p99"] = json::number(hist(t.exec, 0.99));
  j["exec_us_max"] = json::number(hist(t.exec, 2.0));
  j["final_mode"] = safety::to_string(t.final_mode);
  json::Json faults = json::Json::object();
  for (int bit = 0; bit < kFaultFlagCount; ++bit) {
    faults[fault_flag_name(1u << bit)] = t.faults_raised[static_cast<std::size_t>(bit)];
  }
  j["faults_by_cause"] = faults;
  j["version"] = version::project_version();
  j["git_describe"] = version::git_describe();
  return json::dump(j);
}

}  // namespace craned::daemon
