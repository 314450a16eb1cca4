#include "craned/drivers/sim/encoder.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "craned/drivers/parameter_reader.hpp"
#include "craned/drivers/sim/noise.hpp"

namespace craned::drivers::sim {
namespace {
constexpr std::uint64_t kNoiseStream = 0x656e63;  // "enc"
}

SimEncoder::SimEncoder(std::shared_ptr<SimWorld> world) : world_(std::move(world)) {
  if (!world_) throw std::invalid_argument("SimEncoder needs a SimWorld");
}

void SimEncoder::configure(const DriverParameters& parameters) {
  config::MapReader r = read_parameters(parameters);
  using config::Range;
  SimEncoderConfig c;
  c.sample_period_s =
      r.number_or("sample_period_s", c.sample_period_s, Range::open_closed(0.0, 1.0));
  c.latency_s = r.number_or("latency_s", c.latency_s, Range::closed(0.0, 1.0));
  c.noise_std_rad = r.number_or("noise_std_rad", c.noise_std_rad, Range::closed(0.0, 0.1));
  c.counts_per_rev = r.integer_or("counts_per_rev", 0, 0, std::int64_t{1} << 32);
  c.seed = static_cast<std::uint64_t>(
      r.integer_or("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
  if (c.latency_s + c.sample_period_s > world_->history_s()) {
    r.fail("latency_s",
           "latency_s + sample_period_s = " + std::to_string(c.latency_s + c.sample_period_s) +
               " s is longer than the simulated world keeps (world.history_s = " +
               std::to_string(world_->history_s()) + " s)");
  }
  r.finish();
  configure(c);
}

void SimEncoder::configure(const SimEncoderConfig& c) {
  if (c.latency_s + c.sample_period_s > world_->history_s() || !(c.sample_period_s > 0.0)) {
    throw std::invalid_argument("SimEncoder: sample period or latency out of range");
  }
  config_ = c;
  period_ns_ = std::max<TimeNs>(1, from_seconds(c.sample_period_s));
  latency_ns_ = from_seconds(c.latency_s);
  configured_ = true;
}

Result SimEncoder::activate(TimeNs now) {
  if (!configured_) return Result::failure("sim swing sensor: activate() before configure()");
  world_->advance_to(now);
  active_ = true;
  return Result::success();
}

void SimEncoder::deactivate(TimeNs) {
  active_ = false;
  last_.header.valid = false;
}

SwingSample SimEncoder::read(TimeNs now) {
  if (!active_) {
    SwingSample s = last_;
    s.header.valid = false;
    return s;
  }
  world_->advance_to(now);
  if (fault_ == SensorFault::kStale) return last_;
  const TimeNs since = now - world_->epoch() - latency_ns_;
  if (since < 0) return last_;  // nothing measured yet
  const std::int64_t k = since / period_ns_;
  if (k == last_index_) return last_;
  last_index_ = k;

  const TimeNs stamp = world_->epoch() + k * period_ns_;
  double theta = world_->state_at(stamp)[kTheta];
  if (config_.noise_std_rad > 0.0) {
    theta +=
        config_.noise_std_rad * gaussian(config_.seed, kNoiseStream, static_cast<std::uint64_t>(k));
  }
  if (config_.counts_per_rev > 0) {
    const double q = 2.0 * std::numbers::pi / static_cast<double>(config_.counts_per_rev);
    theta = std::round(theta / q) * q;
  }
  last_.header.stamp_ns = stamp;
  last_.header.sequence = static_cast<std::uint32_t>(k + 1);
  last_.header.valid = fault_ != SensorFault::kInvalid;
  last_.theta_rad = theta;
  return last_;
}

}  // namespace craned::drivers::sim
