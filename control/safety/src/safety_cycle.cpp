#include "craned/safety/safety_cycle.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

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

const char* side_name(int side) {
  return side == 1 ? "-x" : "+x";
}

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
      lookahead_(crane),
      trackers_{ObstacleTracker(settings.safe_distance.tracker),
                ObstacleTracker(settings.safe_distance.tracker)},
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
  if (model_.state) {
    try {
      // Unset: 2 mm/s, or a quarter of the speed node spacing on a fine grid
      // of a slow crane (the most the extrapolation is argued for).
      const StatePredictor& p = *model_.state;
      const double quarter_mps = 0.25 * p.envelope().v_mps / (p.spec().v_nodes - 1);
      model_.state->set_speed_tolerance(
          settings_.safe_distance.envelope_speed_tolerance_mps.value_or(
              std::min(kDefaultEnvelopeSpeedToleranceMps, quarter_mps)));
    } catch (const std::invalid_argument& e) {
      throw config::ConfigError("safe_distance.envelope_speed_tolerance_mps", 0,
                                settings_.safe_distance.file + ": " + e.what());
    }
  }
}

void SafetyCycle::set_travel_limits(double x_min_m, double x_max_m) {
  if (!std::isfinite(x_min_m) || !std::isfinite(x_max_m) || !(x_min_m < x_max_m)) {
    throw std::invalid_argument("SafetyCycle: travel limits x_min_m = " + std::to_string(x_min_m) +
                                ", x_max_m = " + std::to_string(x_max_m) +
                                ": both must be finite and x_min_m < x_max_m");
  }
  nominal_->set_travel_limits(x_min_m, x_max_m);
  travel_limits_ = {x_min_m, x_max_m};
}

SafetyCycle::SideZone SafetyCycle::side_zone(int side, const State& s,
                                             double obstacle_velocity_mps) const {
  // The side's frame: the state mirrored so that its direction is +x.
  const double d = side_sign(side);
  const double v = d * s[kV], theta = d * s[kTheta], theta_dot = d * s[kThetaDot];
  SideZone z{};
  z.v_rel_mps = v - d * obstacle_velocity_mps;
  if (settings_.safe_distance.model == PredictorKind::kState) {
    // The envelope is judged at the measured state; the reach and the stop
    // time are the larger of braking now and braking at the next cycle
    // after any force of this period (lookahead.hpp).
    StatePrediction p = model_.state->predict(v, theta, theta_dot);
    if (p.in_envelope) {
      const ReachableBox box = lookahead_.reachable(v, theta, theta_dot);
      const StatePrediction q = model_.state->bound_over_box(box.lo, box.hi);
      p.reach_m = std::max(p.reach_m, box.shift_max_m + q.reach_m);
      p.stop_time_s = std::max(p.stop_time_s, q.stop_time_s);
    }
    // An approaching obstacle keeps coming while the crane brakes.
    const double closing_mps = std::max(z.v_rel_mps - v, 0.0);
    z.x_d_m = p.reach_m + closing_mps * p.stop_time_s;
    z.stop_time_s = p.stop_time_s;
    z.envelope_exit = p.outside;
    z.in_envelope = p.in_envelope;
    z.region = p.region;
  } else {
    // The paper's curve of the relative speed, with the same look-ahead.
    z.x_d_m = model_.velocity.predict(std::max(z.v_rel_mps, 0.0));
    if (std::isfinite(v) && std::isfinite(theta) && std::isfinite(theta_dot)) {
      const ReachableBox box = lookahead_.reachable(v, theta, theta_dot);
      for (const double v_next : {box.lo[0], box.hi[0]}) {
        const double v_rel_next = v_next - d * obstacle_velocity_mps;
        z.x_d_m =
            std::max(z.x_d_m, box.shift_max_m + model_.velocity.predict(std::max(v_rel_next, 0.0)));
      }
    }
    z.stop_time_s = 0.0;
    z.envelope_exit = !std::isfinite(v)                            ? kNotFinite
                      : std::abs(v) <= model_.velocity.v_max_mps() ? kInsideEnvelope
                                                                   : kSpeedOutside;
    z.in_envelope = z.envelope_exit == kInsideEnvelope;
    z.region = -1;
  }
  z.zone = zone_.compute(z.x_d_m, theta, z.v_rel_mps);
  return z;
}

std::uint8_t SafetyCycle::envelope_exit(const State& s) const {
  if (uses_state_model()) return model_.state->envelope_exit(s[kV], s[kTheta], s[kThetaDot]);
  const double v = s[kV];
  return !std::isfinite(v)                            ? kNotFinite
         : std::abs(v) <= model_.velocity.v_max_mps() ? kInsideEnvelope
                                                      : kSpeedOutside;
}

bool SafetyCycle::way_clear(double target_m, double x_m, const CycleOutput& out,
                            RefusalInfo& why) const {
  const double to_go = target_m - x_m;
  const int side =
      std::abs(to_go) <= kTargetDeadbandM ? travel_side_ : side_index(to_go < 0.0 ? -1 : 1);
  const CycleOutput::Side& k = out.sides[static_cast<std::size_t>(side)];
  if (!k.covered) {
    why = {Refusal::kNotCovered, side_sign(side), 0.0};
    return false;
  }
  if (!k.clear || k.clear_for_s < settings_.supervisor.clear_time_s - 1e-9) {
    why = {Refusal::kNotClearLongEnough, k.clear_for_s, settings_.supervisor.clear_time_s};
    return false;
  }
  return true;
}

CycleOutput SafetyCycle::step(const CycleInput& in) {
  CycleOutput out;
  const State& s = in.state;
  const double x = s[kX], v = s[kV], theta = s[kTheta];
  const Mode mode_before = supervisor_.mode();

  // 1. Both corridors, each tracked in the world frame and predicted to this cycle.
  std::array<bool, kSides> gated{};
  for (int side = 0; side < kSides; ++side) {
    const auto i = static_cast<std::size_t>(side);
    const double d = side_sign(side);
    ObstacleMeasurement m = in.obstacles[i];
    m.distance_m *= d;  // along +x, as the tracker wants it
    const ObstacleEstimate e = trackers_[i].update(in.t_s, x, m);
    CycleOutput::Side& k = out.sides[i];
    k.present = e.present;
    k.distance_m = d * e.distance_m;
    k.velocity_mps = e.present ? e.velocity_mps : 0.0;
    k.covered = in.covered[i];
    gated[i] = e.gated;
  }

  // 2. Which sides can brake the crane: the commanded one, and any the
  // trolley moves towards (with hysteresis).
  for (int side = 0; side < kSides; ++side) {
    const double dv = side_sign(side) * v;
    auto& moving = moving_towards_[static_cast<std::size_t>(side)];
    if (dv > kMovingOnMps) {
      moving = true;
    } else if (dv < kMovingOffMps) {
      moving = false;
    }
  }
  if (mode_before == Mode::kMoving && sup_out_.has_target) {
    const double to_go = sup_out_.target_m - x;
    if (std::abs(to_go) > kTargetDeadbandM) commanded_side_ = side_index(to_go < 0.0 ? -1 : 1);
  } else {
    commanded_side_ = -1;
  }
  if (commanded_side_ >= 0) {
    travel_side_ = commanded_side_;
  } else if (moving_towards_[0] != moving_towards_[1]) {
    travel_side_ = moving_towards_[0] ? 0 : 1;
  }

  // 3. The zone of each side, clear timers, and the side with the least margin.
  std::array<SideZone, kSides> zones{};
  int governing = -1;
  bool uncovered = false;
  for (int side = 0; side < kSides; ++side) {
    const auto i = static_cast<std::size_t>(side);
    CycleOutput::Side& k = out.sides[i];
    zones[i] = side_zone(side, s, k.velocity_mps);
    State cruise = State::Zero();
    cruise[kV] = side_sign(side) * crane_.v_max_mps;
    zone_cruise_m_[i] = side_zone(side, cruise, k.velocity_mps).zone.length_m;
    k.watched = moving_towards_[i] || (mode_before == Mode::kMoving && commanded_side_ == side);
    // Clear: nothing inside the zone the move would need at full speed
    // (plus the hysteresis), so that the zone of the new motion fits.
    k.clear =
        k.covered &&
        (!k.present || k.distance_m > zone_cruise_m_[i] + settings_.supervisor.clear_hysteresis_m);
    if (k.clear) {
      if (clear_since_s_[i] < 0.0) clear_since_s_[i] = in.t_s;
      k.clear_for_s = in.t_s - clear_since_s_[i];
    } else {
      clear_since_s_[i] = -1.0;
      k.clear_for_s = 0.0;
    }
    if (!k.watched) continue;
    if (!k.covered) uncovered = true;
    if (k.present) {
      const double margin = k.distance_m - zones[i].zone.length_m;
      if (governing < 0 || margin < out.sides[static_cast<std::size_t>(governing)].distance_m -
                                        zones[static_cast<std::size_t>(governing)].zone.length_m) {
        governing = side;
      }
    }
  }
  const int shown = governing >= 0 ? governing : travel_side_;
  const auto si = static_cast<std::size_t>(shown);
  const SideZone& sz = zones[si];
  const double ds = side_sign(shown);
  out.obstacle_side = shown;
  out.travel_side = travel_side_;
  out.obstacle_present = out.sides[si].present;
  out.obstacle_distance_m = out.sides[si].distance_m;
  out.obstacle_velocity_mps = out.sides[si].velocity_mps;
  out.obstacle_gated = gated[si];
  out.v_rel_mps = sz.v_rel_mps;
  out.x_d_m = sz.x_d_m;
  out.predicted_stop_time_s = sz.stop_time_s;
  out.in_envelope = sz.in_envelope;
  out.envelope_exit = sz.envelope_exit;
  out.prediction_region = sz.region;
  out.zone_length_m = sz.zone.length_m;
  out.predicted_reach_m = x + crane_.rope_length_m * std::sin(theta) + ds * sz.x_d_m;

  // 4. The supervisor.
  SupervisorInput sup_in;
  sup_in.t_s = in.t_s;
  sup_in.commands = in.commands;
  sup_in.fault = in.fault;
  sup_in.at_rest = settings_.rest.at_rest(crane_, s);
  sup_in.arrived = arrived_;
  if (governing >= 0) {
    const SideZone& g = zones[static_cast<std::size_t>(governing)];
    const double d = out.sides[static_cast<std::size_t>(governing)].distance_m;
    sup_in.obstacle_present = true;
    sup_in.obstacle_distance_m = d;
    sup_in.zone_length_m = g.zone.length_m;
    sup_in.front_reach_m = g.zone.front_reach_m;
    sup_in.impact_speed_mps = DangerZone::impact_speed_mps(d, g.zone, g.x_d_m, g.v_rel_mps);
  }
  sup_in.uncovered = uncovered;
  if (in.commands.go_to) {
    if (mode_before == Mode::kHolding) {
      sup_in.goto_allowed = way_clear(in.commands.target_m, x, out, sup_in.goto_refusal);
    } else {
      const double to_go = in.commands.target_m - x;
      const int side = std::abs(to_go) <= kTargetDeadbandM ? -1 : side_index(to_go < 0.0 ? -1 : 1);
      sup_in.goto_allowed = side < 0 || in.covered[static_cast<std::size_t>(side)];
      if (!sup_in.goto_allowed) sup_in.goto_refusal = {Refusal::kNotCovered, side_sign(side), 0.0};
    }
  }
  if (mode_before == Mode::kHolding) {
    if (sup_out_.has_target) {
      sup_in.path_clear = way_clear(sup_out_.target_m, x, out, sup_in.path_refusal);
    } else {
      sup_in.path_refusal = {Refusal::kNotInMode, 0.0, 0.0};
    }
  }
  supervisor_.step(sup_in, sup_out_);

  // 5. The controller it chose.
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
  if (hold_here_pending_) {
    hold_here_pending_ = false;
    if (sup_out_.mode == Mode::kIdle) {  // (a GOTO this cycle started its own move)
      nominal_->set_target(x);
      nominal_->start(s, in.t_s);
      last_actuation_ = Actuation::kNominal;
    }
  }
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
