#include "craned/drivers/sim/world.hpp"

#include <algorithm>
#include <cmath>

namespace craned::drivers::sim {
namespace {

using config::Range;

}  // namespace

SimWorldConfig read_sim_world_config(config::MapReader& r) {
  return read_sim_world_config(r, HoistParams{});
}

SimWorldConfig read_sim_world_config(config::MapReader& r, const HoistParams& hoist) {
  SimWorldConfig c;
  if (r.has("hoist")) c.hoist = read_hoist_profile(r, "hoist", hoist);
  c.tick_s = r.number_or("tick_s", c.tick_s, Range::open_closed(0.0, 0.01));
  c.history_s = r.number_or("history_s", c.history_s, Range::closed(0.01, 60.0));
  if (r.has("initial_state")) {
    auto s = r.map("initial_state");
    c.initial_state = make_state(s.number_or("x_m", 0.0, Range::closed(-1e4, 1e4)),
                                 s.number_or("v_mps", 0.0, Range::closed(-10.0, 10.0)),
                                 s.number_or("theta_rad", 0.0, Range::closed(-1.0, 1.0)),
                                 s.number_or("theta_dot_radps", 0.0, Range::closed(-10.0, 10.0)));
    s.finish();
  }
  static_cast<world::WorldLayout&>(c) = world::read_world_layout(r);
  r.finish();
  return c;
}

double Actuator::force_for(const State& s, double dt_s) {
  double f = 0.0;
  switch (mode) {
    case Mode::kOff:
      return 0.0;
    case Mode::kForce:
      f = force_n;
      break;
    case Mode::kVelocity: {
      // The inverter's speed loop sets the acceleration; the force is what
      // that acceleration needs (eq. 3), within the drive's torque limit.
      accel_mps2 = speed_loop_acceleration(speed_loop, velocity_mps, s[kV], accel_mps2, dt_s);
      f = plant.force_for_acceleration(s, accel_mps2, rope);
      if (std::abs(f) > force_limit_n) {
        f = std::copysign(force_limit_n, f);
        accel_mps2 = plant.trolley_acceleration(s, f, rope);
      }
      return f;
    }
    case Mode::kQuickStop: {
      const double step = decel_mps2 * dt_s;
      double feedforward = 0.0;
      if (std::abs(velocity_mps) <= step) {
        velocity_mps = 0.0;
      } else {
        feedforward = -std::copysign(feedforward_mass_kg * decel_mps2, velocity_mps);
        velocity_mps -= std::copysign(step, velocity_mps);
      }
      f = feedforward + gain_n_per_mps * (velocity_mps - s[kV]);
      break;
    }
  }
  return std::clamp(f, -force_limit_n, force_limit_n);
}

void Actuator::begin_quick_stop(double v_mps, bool off_when_stopped) {
  clear_pending();
  mode = Mode::kQuickStop;
  velocity_mps = v_mps;
  off_at_rest = off_when_stopped;
  command_deadline_ns = kNoDeadline;
}

void Actuator::check_tick(TimeNs tick_start_ns, const State& s) {
  if ((mode == Mode::kForce || mode == Mode::kVelocity) && tick_start_ns >= command_deadline_ns) {
    begin_quick_stop(s[kV], false);  // then hold at rest: see command_deadline_ns
    timed_out_at_ns = tick_start_ns;
  }
  if (mode == Mode::kQuickStop && off_at_rest && velocity_mps == 0.0 &&
      std::abs(s[kV]) <= rest_velocity_mps) {
    mode = Mode::kOff;
    force_n = 0.0;
    stopped_at_ns = tick_start_ns;
  }
}

bool Actuator::schedule_force(TimeNs at_ns, double force) {
  if (pending_count_ == kMaxPending) return false;
  pending_[(pending_head_ + pending_count_) % kMaxPending] = PendingForce{at_ns, force};
  ++pending_count_;
  return true;
}

void Actuator::apply_due(TimeNs tick_start_ns) {
  while (pending_count_ > 0 && pending_[pending_head_].at_ns <= tick_start_ns) {
    force_n = pending_[pending_head_].force_n;
    pending_head_ = (pending_head_ + 1) % kMaxPending;
    --pending_count_;
  }
}

SimWorld::SimWorld(const CraneParams& crane, config::MapReader& world_section)
    : SimWorld(crane, read_sim_world_config(world_section, crane.hoist)) {}

SimWorld::SimWorld(const CraneParams& crane, SimWorldConfig config)
    : plant_(crane),
      config_(std::move(config)),
      tick_ns_(std::max<TimeNs>(1, static_cast<TimeNs>(std::llround(config_.tick_s * 1e9)))),
      state_(config_.initial_state),
      hoist_(crane.hoist, config_.hoist, crane.rope_length_m),
      rope_(hoist_.now()) {
  const auto n = static_cast<std::size_t>(std::ceil(config_.history_s / config_.tick_s)) + 2;
  ring_.assign(n, Entry{config_.initial_state, 0.0, rope_});
  actuator_.force_limit_n = crane.force_max_n;
  actuator_.plant = plant_;
  actuator_.rope = rope_;
  actuator_.speed_loop = crane.drive;
}

void SimWorld::start(TimeNs epoch) {
  reset(epoch, config_.initial_state);
}

void SimWorld::reset(TimeNs epoch, const State& state) {
  started_ = true;
  epoch_ = epoch;
  tick_ = 0;
  state_ = state;
  hoist_.reset(crane().rope_length_m);
  rope_ = hoist_.now();
  std::fill(ring_.begin(), ring_.end(), Entry{state, 0.0, rope_});
  history_misses_ = 0;
}

void SimWorld::advance_to(TimeNs now) {
  if (!started_) start(now);
  if (now < epoch_) return;
  const std::int64_t target = (now - epoch_) / tick_ns_;
  const double dt = static_cast<double>(tick_ns_) * 1e-9;
  const auto n = static_cast<std::int64_t>(ring_.size());
  while (tick_ < target) {
    const TimeNs tick_start = epoch_ + tick_ * tick_ns_;
    actuator_.check_tick(tick_start, state_);
    actuator_.apply_due(tick_start);
    const RopeMotion r = hoist_.tick(to_seconds(tick_start - epoch_), dt);
    actuator_.rope = r;
    const double f = actuator_.force_for(state_, dt);
    state_ = plant_.step(state_, f, dt, r);
    rope_ = hoist_.now();
    rope_.accel_mps2 = r.accel_mps2;
    ++tick_;
    ring_[static_cast<std::size_t>(tick_ % n)] = Entry{state_, f, rope_};
  }
}

std::int64_t SimWorld::tick_index(TimeNs t) const {
  if (t <= epoch_) return 0;
  return std::min<std::int64_t>((t - epoch_) / tick_ns_, tick_);
}

const SimWorld::Entry& SimWorld::entry_at(TimeNs t) const {
  const auto n = static_cast<std::int64_t>(ring_.size());
  std::int64_t k = tick_index(t);
  const std::int64_t oldest = std::max<std::int64_t>(0, tick_ - n + 1);
  if (k < oldest) {
    ++history_misses_;
    k = oldest;
  }
  return ring_[static_cast<std::size_t>(k % n)];
}

const State& SimWorld::state_at(TimeNs t) const {
  return entry_at(t).state;
}
double SimWorld::force_at(TimeNs t) const {
  return entry_at(t).force_n;
}
const RopeMotion& SimWorld::rope_at(TimeNs t) const {
  return entry_at(t).rope;
}

}  // namespace craned::drivers::sim
