#include "craned/safety/lookahead.hpp"

#include <algorithm>
#include <cmath>

namespace craned::safety {

OnePeriodLookahead::OnePeriodLookahead(const CraneParams& crane)
    : model_(planning_model(crane)),
      period_s_(crane.period_s),
      rope_length_m_(crane.rope_length_m),
      input_limit_(planning_input_limit(crane)) {}

ReachableBox OnePeriodLookahead::reachable(double v_mps, double theta_rad,
                                           double theta_dot_radps) const {
  State s;
  s << 0.0, v_mps, theta_rad, theta_dot_radps;
  const State free = model_.A * s;
  const State a = free - model_.B * input_limit_, b = free + model_.B * input_limit_;
  ReachableBox r;
  for (int i = 0; i < 3; ++i) {
    r.lo[static_cast<std::size_t>(i)] = std::min(a[i + 1], b[i + 1]);
    r.hi[static_cast<std::size_t>(i)] = std::max(a[i + 1], b[i + 1]);
  }
  auto shift = [&](const State& n) {
    return n[kX] - v_mps * period_s_ + rope_length_m_ * (std::sin(n[kTheta]) - std::sin(theta_rad));
  };
  r.shift_max_m = std::max(shift(a), shift(b));
  return r;
}

}  // namespace craned::safety
