#include "craned/safety/safety_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "craned/controllers/factory.hpp"

namespace craned::safety {

namespace {
ZoneSettings zone_settings(const CraneParams& crane, const SafeDistanceSettings& s) {
  ZoneSettings z;
  z.payload_width_m = s.payload_width_m;
  z.payload_height_m = s.payload_height_m;
  z.expansion_k = s.expansion_k;
  z.period_s = crane.period_s;
  z.sensor_latency_s = s.sensor_latency_s;
  z.rope_length_m = crane.rope_length_m;
  return z;
}
}  // namespace

ModelFingerprints SafetyCycle::expected_fingerprints(const CraneParams& crane,
                                                     const ControllersConfig& controllers,
                                                     const std::string& normal_kind,
                                                     const std::string& braking_kind) {
  ModelFingerprints f;
  f.crane = fingerprint(crane);
  f.normal_kind = normal_kind;
  f.normal = fingerprint(normal_kind, controllers);
  f.braking_kind = braking_kind;
  f.braking = fingerprint(braking_kind, controllers);
  return f;
}

SafetyCycle::SafetyCycle(const CraneParams& crane,
                         std::shared_ptr<const ControllersConfig> controllers,
                         const std::string& normal_kind, const std::string& braking_kind,
                         const SafetySettings& settings, LearnedModel model)
    : crane_(crane),
      controllers_config_(std::move(controllers)),
      settings_(settings),
      model_(std::move(model)),
      zone_(zone_settings(crane, settings.safe_distance)),
      tracker_(settings.safe_distance.tracker),
      supervisor_(settings.supervisor) {
  if (!controllers_config_)
    throw std::invalid_argument("SafetyCycle: no controllers configuration");
  nominal_ = make_nominal_controller(normal_kind, crane_, *controllers_config_);
  braking_ = make_braking_controller(braking_kind, crane_, *controllers_config_);
  if (settings_.safe_distance.model == PredictorKind::kState && !model_.state) {
    throw config::ConfigError("safe_distance.model", 0,
                              settings_.safe_distance.file +
                                  ": safe_distance.model = state, but the learned model has no "
                                  "state grid (learn it with crane-learn without --velocity-only)");
  }
}

CycleOutput SafetyCycle::step(const CycleInput& in) {
  CycleOutput out;
  const State& s = in.state;
  const double x = s[kX], v = s[kV], theta = s[kTheta], theta_dot = s[kThetaDot];

  // 1. The obstacle, filtered and predicted to this cycle.
  const ObstacleEstimate obstacle = tracker_.update(in.t_s, x, in.obstacle);
  out.obstacle_present = obstacle.present;
  out.obstacle_distance_m = obstacle.distance_m;
  out.obstacle_velocity_mps = obstacle.velocity_mps;
  out.obstacle_gated = obstacle.gated;
  out.v_rel_mps = v - (obstacle.present ? obstacle.velocity_mps : 0.0);

  // 2. Predicted braking reach and the danger zone.
  if (settings_.safe_distance.model == PredictorKind::kState) {
    const StatePrediction p = model_.state->predict(v, theta, theta_dot);
    // An approaching obstacle keeps coming while the crane brakes.
    const double closing_mps = std::max(out.v_rel_mps - v, 0.0);
    out.x_d_m = p.reach_m + closing_mps * p.stop_time_s;
    out.predicted_stop_time_s = p.stop_time_s;
    out.in_envelope = p.in_envelope;
  } else {
    out.x_d_m = model_.velocity.predict(std::max(out.v_rel_mps, 0.0));
    out.in_envelope = std::abs(v) <= model_.velocity.v_max_mps();
  }
  const Zone zone = zone_.compute(out.x_d_m, theta, out.v_rel_mps);
  out.zone_length_m = zone.length_m;
  out.predicted_reach_m = x + crane_.rope_length_m * std::sin(theta) + out.x_d_m;

  // 3. The supervisor.
  SupervisorInput sup_in;
  sup_in.t_s = in.t_s;
  sup_in.commands = in.commands;
  sup_in.fault = in.fault;
  sup_in.at_rest = settings_.rest.at_rest(crane_, s);
  sup_in.arrived = arrived_;
  sup_in.obstacle_present = obstacle.present;
  sup_in.obstacle_distance_m = obstacle.distance_m;
  sup_in.zone_length_m = zone.length_m;
  sup_in.front_reach_m = zone.front_reach_m;
  sup_in.impact_speed_mps =
      DangerZone::impact_speed_mps(obstacle.distance_m, zone, out.x_d_m, out.v_rel_mps);
  supervisor_.step(sup_in, sup_out_);

  // 4. The controller it chose.
  if (sup_out_.start_nominal) {
    nominal_->set_target(sup_out_.target_m);
    nominal_->start(s, in.t_s);
    arrived_ = false;
  }
  if (sup_out_.start_braking ||
      (braking_start_pending_ && sup_out_.actuation == Actuation::kBraking)) {
    braking_->start(s, in.t_s);
  }
  braking_start_pending_ = false;
  Actuation act = sup_out_.actuation;
  if (act == Actuation::kHold) act = last_actuation_;
  double force = 0.0;
  if (act == Actuation::kNominal) {
    force = nominal_->step(s, in.t_s);
    const StepInfo info = nominal_->last_step();
    arrived_ = info.at_rest;
    out.controller_ok = info.ok;
    out.qp_iterations = info.qp_iterations;
  } else if (act == Actuation::kBraking) {
    force = braking_->step(s, in.t_s);
    const StepInfo info = braking_->last_step();
    out.controller_ok = info.ok;
    out.qp_iterations = info.qp_iterations;
  }
  if (act != Actuation::kNone) last_actuation_ = act;
  if (!std::isfinite(force)) {
    force = 0.0;
    out.controller_ok = false;
  }
  // The command is of the drive's kind (both controllers share it): a force,
  // or a speed setpoint (velocity mode: within the speed the braking keeps).
  out.command_kind = command_kind_for(crane_);
  const double limit =
      crane_.velocity_mode() ? std::max(crane_.v_max_mps, std::abs(s[kV])) : crane_.force_max_n;
  out.force_n = std::clamp(force, -limit, limit);

  out.mode = sup_out_.mode;
  out.actuation = act;
  out.reason = sup_out_.reason;
  out.braking_started = sup_out_.start_braking;
  out.has_target = sup_out_.has_target;
  out.target_m = sup_out_.target_m;
  out.events = sup_out_.events;
  return out;
}

}  // namespace craned::safety
