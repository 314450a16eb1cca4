#include "craned/drivers/sim/lidar.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "craned/drivers/parameter_reader.hpp"
#include "craned/drivers/sim/noise.hpp"

namespace craned::drivers::sim {
namespace {
constexpr std::uint64_t kRangeStream = 0x6c6964;    // "lid"
constexpr std::uint64_t kDropoutStream = 0x64726f;  // "dro"

int beams_for(const SimLidarConfig& c) {
  return static_cast<int>(
             std::floor((c.angle_max_rad - c.angle_min_rad) / c.angle_step_rad + 1e-9)) +
         1;
}
}  // namespace

SimLidar::SimLidar(std::shared_ptr<SimWorld> world) : world_(std::move(world)) {
  if (!world_) throw std::invalid_argument("SimLidar needs a SimWorld");
}

void SimLidar::configure(const DriverParameters& parameters) {
  config::MapReader r = read_parameters(parameters);
  using config::Range;
  constexpr double kPi = std::numbers::pi;
  SimLidarConfig c;
  c.mount = config_.mount;  // set_mount(): the pose is the scanner's, not a parameter
  refuse_scanner_mount_keys(r, "drivers.range_scanners[i].mount");
  c.angle_min_rad = r.number_or("angle_min_rad", c.angle_min_rad, Range::closed(-2 * kPi, 2 * kPi));
  c.angle_max_rad = r.number_or("angle_max_rad", c.angle_max_rad, Range::closed(-2 * kPi, 2 * kPi));
  c.angle_step_rad = r.number_or("angle_step_rad", c.angle_step_rad, Range::open_closed(0.0, 0.5));
  c.range_min_m = r.number_or("range_min_m", c.range_min_m, Range::closed(0.0, 10.0));
  c.range_max_m = r.number_or("range_max_m", c.range_max_m, Range::open_closed(0.0, 1000.0));
  c.range_noise_std_m =
      r.number_or("range_noise_std_m", c.range_noise_std_m, Range::closed(0.0, 1.0));
  c.dropout_probability = r.number_or("dropout_probability", 0.0, {0.0, 1.0, false, true});
  c.no_echo_is_nan = r.choice_or("no_echo", "nan", {"nan", "zero"}) == "nan";
  c.scan_period_s = r.number_or("scan_period_s", c.scan_period_s, Range::open_closed(0.0, 1.0));
  c.latency_s = r.number_or("latency_s", c.latency_s, Range::closed(0.0, 1.0));
  c.seed = static_cast<std::uint64_t>(
      r.integer_or("seed", 2, 0, std::numeric_limits<std::int64_t>::max()));
  if (!(c.angle_max_rad > c.angle_min_rad))
    r.fail("angle_max_rad", "must be greater than angle_min_rad");
  if (c.angle_max_rad - c.angle_min_rad > 2 * kPi + 1e-9) {
    r.fail("angle_max_rad", "the field of view angle_max_rad - angle_min_rad is more than 2 pi");
  }
  if (beams_for(c) > RangeScan::kMaxBeams) {
    r.fail("angle_step_rad", "gives " + std::to_string(beams_for(c)) + " beams, at most " +
                                 std::to_string(RangeScan::kMaxBeams) + " fit in a RangeScan");
  }
  if (!(c.range_max_m > c.range_min_m)) r.fail("range_max_m", "must be greater than range_min_m");
  if (c.latency_s + c.scan_period_s > world_->history_s()) {
    r.fail("latency_s",
           "latency_s + scan_period_s = " + std::to_string(c.latency_s + c.scan_period_s) +
               " s is longer than the simulated world keeps (world.history_s = " +
               std::to_string(world_->history_s()) + " s)");
  }
  r.finish();
  configure(c);
}

void SimLidar::configure(const SimLidarConfig& c) {
  if (!(c.angle_step_rad > 0.0) || !(c.angle_max_rad > c.angle_min_rad) ||
      beams_for(c) > RangeScan::kMaxBeams || c.latency_s + c.scan_period_s > world_->history_s() ||
      !(c.scan_period_s > 0.0)) {
    throw std::invalid_argument(
        "SimLidar: field of view, resolution, period or latency out of range");
  }
  config_ = c;
  beams_ = beams_for(c);
  period_ns_ = std::max<TimeNs>(1, from_seconds(c.scan_period_s));
  latency_ns_ = from_seconds(c.latency_s);
  scan_ = RangeScan{};
  scan_.count = beams_;
  scan_.angle_start_rad = static_cast<float>(c.angle_min_rad);
  scan_.angle_step_rad = static_cast<float>(c.angle_step_rad);
  scan_.range_min_m = static_cast<float>(c.range_min_m);
  scan_.range_max_m = static_cast<float>(c.range_max_m);
  last_index_ = -1;
  configured_ = true;
}

Result SimLidar::activate(TimeNs now) {
  if (!configured_) return Result::failure("sim range scanner: activate() before configure()");
  world_->advance_to(now);
  active_ = true;
  return Result::success();
}

void SimLidar::deactivate(TimeNs) {
  active_ = false;
}

void SimLidar::take_scan(std::int64_t k) {
  const TimeNs stamp = world_->epoch() + k * period_ns_;
  const double t_s = world_->seconds_since_epoch(stamp);
  const double trolley_x = world_->state_at(stamp)[kX];
  const ScannerMount& m = config_.mount;
  const double ox = trolley_x + m.x_offset_m, oy = m.y_offset_m;
  const float no_echo = config_.no_echo_is_nan ? std::numeric_limits<float>::quiet_NaN() : 0.0f;
  const auto scan_id =
      static_cast<std::uint64_t>(k) * static_cast<std::uint64_t>(RangeScan::kMaxBeams);

  for (int i = 0; i < beams_; ++i) {
    const double angle = config_.angle_min_rad + i * config_.angle_step_rad;
    double r = world_->cast_ray(ox, oy, m.yaw_rad + angle, t_s);
    const auto id = scan_id + static_cast<std::uint64_t>(i);
    if (config_.range_noise_std_m > 0.0 && std::isfinite(r)) {
      r += config_.range_noise_std_m * gaussian(config_.seed, kRangeStream, id);
    }
    const bool dropped = config_.dropout_probability > 0.0 &&
                         uniform01(config_.seed, kDropoutStream, id) < config_.dropout_probability;
    scan_.range_m[static_cast<std::size_t>(i)] =
        (dropped || !(r <= config_.range_max_m) || r <= 0.0) ? no_echo : static_cast<float>(r);
  }
  scan_.header.stamp_ns = stamp;
  scan_.header.sequence = static_cast<std::uint32_t>(k + 1);
  scan_.header.valid = fault_ != SensorFault::kInvalid;
}

bool SimLidar::read(TimeNs now, RangeScan& out) {
  if (!active_) return false;
  world_->advance_to(now);
  if (fault_ != SensorFault::kStale) {
    const TimeNs since = now - world_->epoch() - latency_ns_;
    if (since >= 0) {
      const std::int64_t k = since / period_ns_;
      if (k != last_index_) {
        last_index_ = k;
        take_scan(k);
      }
    }
  }
  if (last_index_ < 0) return false;
  out = scan_;
  return true;
}

}  // namespace craned::drivers::sim
