// Simulated swing-angle encoder (driver type "sim", kind "swing_sensor").
// Reads theta from the shared SimWorld: sample k is measured at
// epoch + k * sample_period_s, becomes available latency_s later, and carries
// its measurement time as its stamp and k + 1 as its sequence (so a reader
// that skips samples sees the sequence jump). Gaussian noise is reproducible
// per sample (seed, k); optional quantisation to the encoder's counts.
//
// YAML (the driver's mapping; every key optional):
//   sample_period_s: 0.01    # (0, 1]
//   latency_s: 0.0           # [0, 1]; latency + period must fit in world.history_s
//   noise_std_rad: 0.0       # standard deviation of the added noise
//   counts_per_rev: 0        # 0: no quantisation; else theta is rounded to 2 pi / counts
//   seed: 1
//
// Threads: configure/activate/deactivate at start-up and shut-down; read() is RT.
#pragma once

#include <cstdint>
#include <memory>

#include "craned/drivers/driver.hpp"
#include "craned/drivers/sim/world.hpp"

namespace craned::drivers::sim {

/// Test hook: failures a sensor can show.
enum class SensorFault {
  kNone,
  kStale,    ///< no new samples: read() keeps returning the last one
  kInvalid,  ///< new samples arrive with header.valid = false
};

struct SimEncoderConfig {
  double sample_period_s = 0.01;
  double latency_s = 0.0;
  double noise_std_rad = 0.0;
  std::int64_t counts_per_rev = 0;
  std::uint64_t seed = 1;
};

class SimEncoder final : public SwingAngleSensor {
 public:
  explicit SimEncoder(std::shared_ptr<SimWorld> world);

  void configure(const DriverParameters& params) override;
  void configure(const SimEncoderConfig& config);
  Result activate(TimeNs now) override;
  void deactivate(TimeNs now) override;
  /// RT. Before activate() / after deactivate(): a sample with valid = false.
  SwingSample read(TimeNs now) override;

  void inject_fault(SensorFault fault) { fault_ = fault; }
  const SimEncoderConfig& config() const { return config_; }

 private:
  std::shared_ptr<SimWorld> world_;
  SimEncoderConfig config_;
  TimeNs period_ns_ = 0, latency_ns_ = 0;
  bool configured_ = false;
  bool active_ = false;
  SensorFault fault_ = SensorFault::kNone;
  std::int64_t last_index_ = -1;
  SwingSample last_;
};

}  // namespace craned::drivers::sim
