#include "craned/drivers/sim/world.hpp"

#include <algorithm>
#include <cmath>

namespace craned::drivers::sim {
namespace {

using config::Range;

constexpr double kInf = std::numeric_limits<double>::infinity();

Obstacle read_obstacle(config::MapReader& r) {
  Obstacle o;
  o.shape = r.choice("shape", {"circle", "box"}) == "box" ? Obstacle::Shape::kBox
                                                          : Obstacle::Shape::kCircle;
  o.x_m = r.number("x_m", Range::closed(-1e4, 1e4));
  o.y_m = r.number("y_m", Range::closed(-1e4, 1e4));
  o.width_m = r.number("width_m", Range::open_closed(0.0, 1e3));
  if (o.shape == Obstacle::Shape::kBox) {
    o.length_m = r.number_or("length_m", o.width_m, Range::open_closed(0.0, 1e4));
  } else {
    o.length_m = o.width_m;  // length_m is left unread: a circle with it is rejected by finish()
  }
  o.vx_mps = r.number_or("vx_mps", 0.0, Range::closed(-20.0, 20.0));
  o.vy_mps = r.number_or("vy_mps", 0.0, Range::closed(-20.0, 20.0));
  o.appear_s = r.number_or("appear_s", 0.0, Range::closed(0.0, 1e7));
  if (r.has("disappear_s")) {
    o.disappear_s = r.number("disappear_s", Range::closed(0.0, 1e7));
    if (!(o.disappear_s > o.appear_s)) r.fail("disappear_s", "must be after appear_s");
  }
  r.finish();
  return o;
}

// Ray o + s d (|d| = 1), s >= 0, against a circle; kInf when missed.
double ray_circle(double ox, double oy, double dx, double dy, double cx, double cy, double radius) {
  const double fx = ox - cx, fy = oy - cy;
  const double b = fx * dx + fy * dy;
  const double c = fx * fx + fy * fy - radius * radius;
  if (c <= 0.0) return 0.0;  // origin inside
  const double disc = b * b - c;
  if (disc < 0.0) return kInf;
  const double s = -b - std::sqrt(disc);
  return s >= 0.0 ? s : kInf;
}

// Ray against an axis-aligned box (slab method); kInf when missed.
double ray_box(double ox, double oy, double dx, double dy, double x0, double x1, double y0,
               double y1) {
  double s_in = -kInf, s_out = kInf;
  const double o[2] = {ox, oy}, d[2] = {dx, dy}, lo[2] = {x0, y0}, hi[2] = {x1, y1};
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < lo[a] || o[a] > hi[a]) return kInf;
      continue;
    }
    double s0 = (lo[a] - o[a]) / d[a], s1 = (hi[a] - o[a]) / d[a];
    if (s0 > s1) std::swap(s0, s1);
    s_in = std::max(s_in, s0);
    s_out = std::min(s_out, s1);
  }
  if (s_out < s_in || s_out < 0.0) return kInf;
  return std::max(s_in, 0.0);
}

// From inside the hall, the distance to the wall the ray leaves through.
double ray_hall_exit(double ox, double oy, double dx, double dy, const Hall& h) {
  if (ox < h.x_min_m || ox > h.x_max_m || oy < h.y_min_m || oy > h.y_max_m) return kInf;
  double s = kInf;
  if (dx > 1e-15) s = std::min(s, (h.x_max_m - ox) / dx);
  if (dx < -1e-15) s = std::min(s, (h.x_min_m - ox) / dx);
  if (dy > 1e-15) s = std::min(s, (h.y_max_m - oy) / dy);
  if (dy < -1e-15) s = std::min(s, (h.y_min_m - oy) / dy);
  return s;
}

}  // namespace

SimWorldConfig read_sim_world_config(config::MapReader& r) {
  SimWorldConfig c;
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
  if (r.has("hall")) {
    auto h = r.map("hall");
    c.has_hall = true;
    c.hall.x_min_m = h.number("x_min_m", Range::closed(-1e4, 1e4));
    c.hall.x_max_m = h.number("x_max_m", Range::closed(-1e4, 1e4));
    c.hall.y_min_m = h.number("y_min_m", Range::closed(-1e4, 1e4));
    c.hall.y_max_m = h.number("y_max_m", Range::closed(-1e4, 1e4));
    if (!(c.hall.x_max_m > c.hall.x_min_m)) h.fail("x_max_m", "must be greater than x_min_m");
    if (!(c.hall.y_max_m > c.hall.y_min_m)) h.fail("y_max_m", "must be greater than y_min_m");
    h.finish();
  }
  if (r.has("obstacles")) {
    for (auto& o : r.maps("obstacles")) c.obstacles.push_back(read_obstacle(o));
  }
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
    case Mode::kVelocity:
      f = gain_n_per_mps * (velocity_mps - s[kV]);
      break;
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
    : SimWorld(crane, read_sim_world_config(world_section)) {}

SimWorld::SimWorld(const CraneParams& crane, SimWorldConfig config)
    : plant_(crane),
      config_(std::move(config)),
      tick_ns_(std::max<TimeNs>(1, static_cast<TimeNs>(std::llround(config_.tick_s * 1e9)))),
      state_(config_.initial_state) {
  const auto n = static_cast<std::size_t>(std::ceil(config_.history_s / config_.tick_s)) + 2;
  ring_.assign(n, Entry{config_.initial_state, 0.0});
  actuator_.force_limit_n = crane.force_max_n;
}

void SimWorld::start(TimeNs epoch) {
  reset(epoch, config_.initial_state);
}

void SimWorld::reset(TimeNs epoch, const State& state) {
  started_ = true;
  epoch_ = epoch;
  tick_ = 0;
  state_ = state;
  std::fill(ring_.begin(), ring_.end(), Entry{state, 0.0});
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
    const double f = actuator_.force_for(state_, dt);
    state_ = plant_.step(state_, f, dt);
    ++tick_;
    ring_[static_cast<std::size_t>(tick_ % n)] = Entry{state_, f};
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

double SimWorld::cast_ray(double ox, double oy, double angle_rad, double t_s) const {
  const double dx = std::cos(angle_rad), dy = std::sin(angle_rad);
  double best = config_.has_hall ? ray_hall_exit(ox, oy, dx, dy, config_.hall) : kInf;
  for (const Obstacle& o : config_.obstacles) {
    if (!o.present_at(t_s)) continue;
    const double cx = o.x_at(t_s), cy = o.y_at(t_s);
    const double s = o.shape == Obstacle::Shape::kCircle
                         ? ray_circle(ox, oy, dx, dy, cx, cy, 0.5 * o.width_m)
                         : ray_box(ox, oy, dx, dy, cx - 0.5 * o.length_m, cx + 0.5 * o.length_m,
                                   cy - 0.5 * o.width_m, cy + 0.5 * o.width_m);
    best = std::min(best, s);
  }
  return best;
}

}  // namespace craned::drivers::sim
