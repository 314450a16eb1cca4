// Simulated 2D lidar (driver type "sim", kind "range_scanner"), mounted on the
// trolley. Scan k is taken at epoch + k * scan_period_s (all beams at once),
// becomes available latency_s later, and ray-casts the SimWorld's obstacles and
// walls from the scanner's pose at that time. A return beyond range_max_m, or a
// missing one (probability dropout_probability per beam), is reported as "no
// echo" (NaN or 0, see no_echo). Noise is reproducible per (seed, scan, beam).
//
// Its mounting pose on the trolley is the scanner's (drivers.range_scanners[i].mount,
// craned/drivers/scanner_mount.hpp), handed over with set_mount() by the
// daemon; the parameters may not give it again.
//
// YAML (the driver's mapping; every key optional):
//   angle_min_rad: -1.5707963  # first beam, scanner frame
//   angle_max_rad:  1.5707963  # last beam (field of view = max - min, at most 2 pi)
//   angle_step_rad: 0.0087266  # angular resolution (0.5 deg); at most RangeScan::kMaxBeams beams
//   range_min_m: 0.05
//   range_max_m: 20.0
//   range_noise_std_m: 0.0
//   dropout_probability: 0.0   # [0, 1)
//   no_echo: nan               # nan | zero: how a missing return is written
//   scan_period_s: 0.04        # (0, 1]
//   latency_s: 0.0             # latency + period must fit in world.history_s
//   seed: 2
//
// Threads: configure/activate/deactivate at start-up and shut-down; read() is
// RT (ray-casting on a new scan, a copy otherwise; allocation-free).
#pragma once

#include <cstdint>
#include <memory>

#include "craned/drivers/driver.hpp"
#include "craned/drivers/scanner_mount.hpp"
#include "craned/drivers/sim/encoder.hpp"
#include "craned/drivers/sim/world.hpp"

namespace craned::drivers::sim {

struct SimLidarConfig {
  ScannerMount mount;
  double angle_min_rad = -1.5707963267948966;
  double angle_max_rad = 1.5707963267948966;
  double angle_step_rad = 0.008726646259971648;
  double range_min_m = 0.05;
  double range_max_m = 20.0;
  double range_noise_std_m = 0.0;
  double dropout_probability = 0.0;
  bool no_echo_is_nan = true;
  double scan_period_s = 0.04;
  double latency_s = 0.0;
  std::uint64_t seed = 2;
};

class SimLidar final : public RangeScanner {
 public:
  explicit SimLidar(std::shared_ptr<SimWorld> world);

  void configure(const DriverParameters& params) override;
  void configure(const SimLidarConfig& config);
  /// Where the simulated scanner sits on the trolley (start-up; kept by configure()).
  void set_mount(const ScannerMount& mount) { config_.mount = mount; }
  Result activate(TimeNs now) override;
  void deactivate(TimeNs now) override;
  /// RT. False before the first scan (and when not active).
  bool read(TimeNs now, RangeScan& out) override;

  void inject_fault(SensorFault fault) { fault_ = fault; }
  const SimLidarConfig& config() const { return config_; }
  int beam_count() const { return beams_; }

 private:
  void take_scan(std::int64_t k);

  std::shared_ptr<SimWorld> world_;
  SimLidarConfig config_;
  int beams_ = 0;
  TimeNs period_ns_ = 0, latency_ns_ = 0;
  bool configured_ = false;
  bool active_ = false;
  SensorFault fault_ = SensorFault::kNone;
  std::int64_t last_index_ = -1;
  RangeScan scan_;
};

}  // namespace craned::drivers::sim
