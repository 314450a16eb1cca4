// Simulated rope length sensor (driver type "sim", kind "rope_length_sensor"):
// an encoder on the hoist drum of the shared SimWorld. Sample k is measured
// at epoch + k * sample_period_s, becomes available latency_s later, carries
// its measurement time as its stamp and k + 1 as its sequence. The length is
// the world's rope (SimWorld::rope_at, the hoist profile of world.hoist),
// with reproducible Gaussian noise per sample (seed, k) and optionally
// quantised to the drum encoder's metres per count.
//
// YAML (the driver's mapping; every key optional):
//   sample_period_s: 0.01    # (0, 1]
//   latency_s: 0.0           # [0, 1]; latency + period must fit in world.history_s
//   noise_std_m: 0.0         # standard deviation of the added noise, m
//   metres_per_count: 0.0    # 0: no quantisation; else rounded to this step (drum scale)
//   seed: 1
//
// Threads: configure/activate/deactivate at start-up and shut-down; read() is RT.
#pragma once

#include <cstdint>
#include <memory>

#include "craned/drivers/rope_length.hpp"
#include "craned/drivers/sim/encoder.hpp"
#include "craned/drivers/sim/world.hpp"

namespace craned::drivers::sim {

struct SimHoistEncoderConfig {
  double sample_period_s = 0.01;
  double latency_s = 0.0;
  double noise_std_m = 0.0;
  double metres_per_count = 0.0;
  std::uint64_t seed = 1;
};

class SimHoistEncoder final : public RopeLengthSensor {
 public:
  explicit SimHoistEncoder(std::shared_ptr<SimWorld> world);

  void configure(const DriverParameters& params) override;
  void configure(const SimHoistEncoderConfig& config);
  Result activate(TimeNs now) override;
  void deactivate(TimeNs now) override;
  /// RT. Before activate() / after deactivate(): a sample with valid = false.
  RopeLengthSample read(TimeNs now) override;

  /// Test hooks: no new samples / invalid samples (SensorFault), and a
  /// fixed offset added to every new sample (a slipped drum, a wrong
  /// reference), m; NaN makes every new sample NaN.
  void inject_fault(SensorFault fault) { fault_ = fault; }
  void inject_offset(double offset_m) { offset_m_ = offset_m; }
  const SimHoistEncoderConfig& config() const { return config_; }

 private:
  std::shared_ptr<SimWorld> world_;
  SimHoistEncoderConfig config_;
  TimeNs period_ns_ = 0, latency_ns_ = 0;
  bool configured_ = false;
  bool active_ = false;
  SensorFault fault_ = SensorFault::kNone;
  double offset_m_ = 0.0;
  std::int64_t last_index_ = -1;
  RopeLengthSample last_;
};

}  // namespace craned::drivers::sim
