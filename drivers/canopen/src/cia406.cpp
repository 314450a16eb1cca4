#include "craned/drivers/canopen/cia406.hpp"

#include <cmath>
#include <numbers>

namespace craned::drivers::canopen {

double EncoderScaling::angle_rad(std::int64_t raw) const {
  // Difference from the zero offset modulo the total range, mapped into
  // [-range/2, range/2) so that a swing through the offset does not wrap.
  const auto range = static_cast<std::int64_t>(total_range);
  const std::int64_t r = ((raw % range) + range) % range;
  const std::int64_t z = static_cast<std::int64_t>(zero_offset_counts) % range;
  std::int64_t d = (r - z + range) % range;
  if (d >= (range + 1) / 2) d -= range;
  return static_cast<double>(direction) * 2.0 * std::numbers::pi * static_cast<double>(d) /
         static_cast<double>(steps_per_rev);
}

std::uint32_t EncoderScaling::counts(double theta_rad) const {
  const double steps = static_cast<double>(direction) * theta_rad / (2.0 * std::numbers::pi) *
                       static_cast<double>(steps_per_rev);
  const auto range = static_cast<std::int64_t>(total_range);
  std::int64_t c =
      static_cast<std::int64_t>(zero_offset_counts % total_range) + std::llround(steps);
  c %= range;
  if (c < 0) c += range;
  return static_cast<std::uint32_t>(c);
}

bool RatePlausibility::check(TimeNs stamp_ns, double theta_rad) {
  if (!std::isfinite(theta_rad)) return false;
  bool ok = true;
  if (have_prev_) {
    const TimeNs dt_ns = stamp_ns - prev_ns_;
    const double change = std::abs(theta_rad - prev_rad_);
    const double dt_s = dt_ns > 0 ? to_seconds(dt_ns) : 0.0;
    ok = change <= max_rate_radps_ * dt_s + tolerance_rad_;
  }
  have_prev_ = true;
  prev_ns_ = stamp_ns;
  prev_rad_ = theta_rad;
  return ok;
}

}  // namespace craned::drivers::canopen
