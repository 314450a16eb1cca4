// Obstacles from a scan: which lidar returns lie in the corridor that the
// (expanded) payload sweeps ahead of it, grouped into objects, and how far
// along the rail the nearest object is. One ObstacleDetection per scan; the
// obstacle's velocity is estimated downstream (craned_safety's ObstacleTracker
// consumes successive distance_m values).
//
// Geometry, in crane coordinates (x along the rail relative to the trolley,
// y lateral; craned/drivers/scanner_mount.hpp), with s = direction * x the
// distance ahead in the direction of travel:
//
//   corridor:  |y| <= h (1 + K) / 2 + lateral_margin_m
//              s_rear <= s <= look_ahead_m,
//              s_rear = direction * l sin(theta) - w (1 + K) / 2   (the expanded payload's rear
//              edge)
//
// (w, h, K: the payload's width, height and expansion coefficient, paper
// eq. 21; l: the rope length.) distance_m is s of the nearest in-corridor point
// of the nearest accepted cluster, measured from the trolley; it is negative
// when something is already beside or under the payload behind the trolley.
//
// Returns: a range that is NaN, <= 0, below range_min_m or above range_max_m
// is "no echo". No echo is never "clear": a beam that crosses the corridor and
// has no echo, or is stopped before it reaches the corridor, is "blind", and a
// scan whose blind fraction of corridor beams exceeds max_blind_fraction (or
// whose rays miss the corridor altogether, or that the scanner marked invalid)
// is degraded: the loop must treat it like a stale scan. An obstacle found in
// a degraded scan is still reported.
//
// Clusters: consecutive valid returns (skipping no-echo beams) belong together
// when they are closer than max(cluster_gap_m, 3 r dphi (skipped + 1)), r the
// range and dphi the beam spacing (so a far object is not split); a full-circle
// scan is joined across its seam. A cluster touching the corridor is accepted
// when it has at least
//   clamp(floor(0.5 * min_object_width_m / (r dphi)), 1, min_cluster_points)
// points (r: its nearest range) or spans at least min_object_width_m / 2: half
// the beams the smallest object to protect would cover at that range. A lone
// spurious return near the scanner is rejected; far away, where a person covers
// only a beam or two, it is accepted (the detector errs on the side of braking).
// The size test counts the whole cluster, so a person standing at the
// corridor's edge with only part of the body inside is not filtered out.
//
// Coverage: the detector never assumes that a scanner sees the corridor.
// Each scan reports, as coverage_mask, which of kCoverageSamples fixed points
// of the corridor (three lines: its centre and both lateral edges, each at
// kCoverageStations stations from the expanded payload's front edge,
// s = w (1 + K) / 2, out to look_ahead_m) lie inside this scan's field of view
// (its first to last beam) and between its range_min and range_max. A scan
// that is invalid or degraded covers nothing (mask 0). Several scanners: a
// direction is covered when the OR of the masks of its usable scans is
// kCoverageFull (ObstacleDetector::covered()).
//
// Both directions: detect() looks at one corridor (the direction given); the
// daemon calls it for +x and -x on every scan so that both are watched all
// the time and the choice of which one brakes the crane is made downstream
// (craned/safety/safety_cycle.hpp), from the commanded motion.
//
// YAML (the perception mapping; every key optional; the scanner's mounting
// pose is NOT here but with the scanner, drivers.range_scanners[i].mount, see
// craned/drivers/scanner_mount.hpp; the daemon copies it into
// ObstacleDetectorConfig::mount, and giving it here too is an error):
//   lateral_margin_m: 0.1    # added to the corridor's half-width
//   look_ahead_m: 10.0       # corridor length ahead of the trolley
//   cluster_gap_m: 0.2       # the smallest gap between two objects
//   min_cluster_points: 3
//   min_object_width_m: 0.2  # the smallest object to protect (a person's leg, seen from the side)
//   max_blind_fraction: 0.2  # of the corridor's beams, before the scan is degraded
//   fusion_tolerance_m: 0.05 # several scanners: two nearest points closer than this along the
//                            # rail are the same object (craned::safety::fuse_measurements)
//
// Threads: construction at start-up (sizes every buffer); detect() is RT
// (allocation-free, no logging).
#pragma once

#include <cstdint>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/scanner_mount.hpp"
#include "craned/drivers/types.hpp"
#include "craned/model/crane_params.hpp"

namespace craned::perception {

/// The payload's size (paper eq. 21): w along the rail, h across it, K the expansion coefficient.
struct PayloadEnvelope {
  double width_m = 0.1;
  double height_m = 0.1;
  double expansion_k = 0.8;
};

/// Reads width_m, height_m, expansion_k (all required) from `section` (strict; calls finish()).
PayloadEnvelope read_payload_envelope(config::MapReader& section);

struct ObstacleDetectorConfig {
  drivers::ScannerMount mount;  ///< from the scanner's entry (drivers.range_scanners[i].mount)
  double lateral_margin_m = 0.1;
  double look_ahead_m = 10.0;
  double cluster_gap_m = 0.2;
  int min_cluster_points = 3;
  double min_object_width_m = 0.2;
  double max_blind_fraction = 0.2;
  double fusion_tolerance_m = 0.05;
};

/// Reads the perception mapping (strict; calls finish(); `mount` is left at
/// its default for the caller to set). Throws config::ConfigError.
ObstacleDetectorConfig read_obstacle_detector_config(config::MapReader& section);

/// The result for one scan. Fixed size.
struct ObstacleDetection {
  drivers::TimeNs stamp_ns = 0;  ///< the scan's stamp (when it was measured)
  std::uint32_t sequence = 0;    ///< the scan's sequence
  bool degraded = true;          ///< too little of the corridor seen: treat as stale/invalid
  bool present = false;          ///< an obstacle is in the corridor
  double distance_m = 0.0;  ///< along the rail, trolley to the obstacle's nearest point, ahead in
                            ///< the direction of travel
  double lateral_m = 0.0;   ///< y of that point
  double width_m = 0.0;     ///< the cluster's extent (first to last point)
  int points = 0;           ///< returns in that cluster
  // Diagnostics.
  int corridor_beams = 0;     ///< beams whose ray crosses the corridor
  int blind_beams = 0;        ///< of those: no echo, or stopped before the corridor
  int clusters = 0;           ///< clusters touching the corridor
  int rejected_clusters = 0;  ///< of those, too small to be an object
  /// Which corridor sample points this scan sees (0 when degraded); see above.
  std::uint64_t coverage_mask = 0;
};

inline constexpr int kCoverageStations = 21;
inline constexpr int kCoverageSamples = 3 * kCoverageStations;  ///< <= 64
inline constexpr std::uint64_t kCoverageFull = (std::uint64_t{1} << kCoverageSamples) - 1;

class ObstacleDetector {
 public:
  ObstacleDetector(const CraneParams& crane, const PayloadEnvelope& payload,
                   config::MapReader& section);
  ObstacleDetector(const CraneParams& crane, const PayloadEnvelope& payload,
                   const ObstacleDetectorConfig& config);

  /// RT. `theta_rad`: the present swing angle (moves the payload's rear edge);
  /// `direction`: +1 travelling towards +x, -1 towards -x (0 counts as +1).
  ObstacleDetection detect(const drivers::RangeScan& scan, double theta_rad, int direction);

  /// The corridor in (s, y): s from s_rear_m to s_front_m, |y| <= half_width_m.
  struct Corridor {
    double s_rear_m;
    double s_front_m;
    double half_width_m;
  };
  Corridor corridor(double theta_rad, int direction) const;
  /// The coverage mask of `scan` for the corridor towards `direction`
  /// (geometry only: field of view and range limits). RT.
  std::uint64_t coverage_mask(const drivers::RangeScan& scan, int direction) const;
  /// Whether the OR of several scans' masks covers the whole corridor.
  static bool covered(std::uint64_t mask) { return (mask & kCoverageFull) == kCoverageFull; }
  const ObstacleDetectorConfig& config() const { return config_; }

 private:
  struct Cluster {
    int first_point;  ///< index into the point buffers
    int last_point;
    int count;
    bool in_corridor;
    double nearest_s;  ///< smallest s of its in-corridor points
    double nearest_y;
    double min_range;
  };

  CraneParams crane_;
  PayloadEnvelope payload_;
  ObstacleDetectorConfig config_;
  // Fixed-size work buffers (RangeScan::kMaxBeams each), sized in the constructor.
  std::vector<double> px_, py_, range_;  ///< valid returns in crane coordinates, in beam order
  std::vector<int> beam_;                ///< their beam index
  std::vector<Cluster> clusters_;
};

}  // namespace craned::perception
