#include "craned/drivers/sim/hoist_encoder.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "craned/drivers/parameter_reader.hpp"
#include "craned/drivers/sim/noise.hpp"

namespace craned::drivers::sim {
namespace {
constexpr std::uint64_t kNoiseStream = 0x686f6973;  // "hois"
}

SimHoistEncoder::SimHoistEncoder(std::shared_ptr<SimWorld> world) : world_(std::move(world)) {
  if (!world_) throw std::invalid_argument("SimHoistEncoder needs a SimWorld");
}

void SimHoistEncoder::configure(const DriverParameters& parameters) {
  config::MapReader r = read_parameters(parameters);
  using config::Range;
  SimHoistEncoderConfig c;
  c.sample_period_s =
      r.number_or("sample_period_s", c.sample_period_s, Range::open_closed(0.0, 1.0));
  c.latency_s = r.number_or("latency_s", c.latency_s, Range::closed(0.0, 1.0));
  c.noise_std_m = r.number_or("noise_std_m", c.noise_std_m, Range::closed(0.0, 0.1));
  c.metres_per_count = r.number_or("metres_per_count", 0.0, Range::closed(0.0, 0.1));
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

void SimHoistEncoder::configure(const SimHoistEncoderConfig& c) {
  if (c.latency_s + c.sample_period_s > world_->history_s() || !(c.sample_period_s > 0.0)) {
    throw std::invalid_argument("SimHoistEncoder: sample period or latency out of range");
  }
  config_ = c;
  period_ns_ = std::max<TimeNs>(1, from_seconds(c.sample_period_s));
  latency_ns_ = from_seconds(c.latency_s);
  configured_ = true;
}

Result SimHoistEncoder::activate(TimeNs now) {
  if (!configured_) return Result::failure("sim rope length sensor: activate() before configure()");
  world_->advance_to(now);
  active_ = true;
  return Result::success();
}

void SimHoistEncoder::deactivate(TimeNs) {
  active_ = false;
  last_.header.valid = false;
}

RopeLengthSample SimHoistEncoder::read(TimeNs now) {
  if (!active_) {
    RopeLengthSample s = last_;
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
  double length = world_->rope_at(stamp).length_m;
  if (config_.noise_std_m > 0.0) {
    length +=
        config_.noise_std_m * gaussian(config_.seed, kNoiseStream, static_cast<std::uint64_t>(k));
  }
  if (config_.metres_per_count > 0.0) {
    length = std::round(length / config_.metres_per_count) * config_.metres_per_count;
  }
  last_.header.stamp_ns = stamp;
  last_.header.sequence = static_cast<std::uint32_t>(k + 1);
  last_.header.valid = fault_ != SensorFault::kInvalid;
  last_.length_m = length + offset_m_;
  return last_;
}

}  // namespace craned::drivers::sim
