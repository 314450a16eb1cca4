// sick-sim's scanner and telegram encoder. The world it scans is craned's one
// world (craned/world/world_layout.hpp: walls, boxes and circles by their
// centre, motion, appear/disappear), ray-cast by the same code as the sim
// drivers' SimWorld; this file adds only the scanner (pose in the world,
// resolution, field of view, noise, missing returns) and the CoLa A
// `sSN LMDscandata` telegram an LMS1xx sends. Pure: time is the scan index.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "craned/world/world_layout.hpp"

namespace craned::sicksim {

struct ScannerModel {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;  ///< pose of the scanner in the world
  double frequency_hz = 25.0;
  double resolution_deg = 0.5;
  double fov_deg = 270.0;            ///< centred on the scanner's x axis
  double range_max_m = 20.0;         ///< no echo beyond
  double noise_m = 0.0;              ///< standard deviation of the range noise
  double missing_probability = 0.0;  ///< a return is dropped (sent as 0)
  bool rssi = false;                 ///< append an 8-bit RSSI1 channel
  int beams() const;                 ///< fov / resolution + 1
  /// Direction of beam i in the world frame.
  double beam_angle_rad(int i) const;
};

struct World {
  ScannerModel scanner;
  world::WorldLayout layout;  ///< what the scanner sees (world::WorldLayout::cast_ray)
};

/// Reads a sick-sim world file strictly: an optional `scanner:` mapping
/// (x_m, y_m, yaw_deg, frequency_hz, resolution_deg, fov_deg, range_max_m,
/// noise_m, missing_probability, rssi) and an optional `world:` mapping with
/// the layout keys of craned/world/world_layout.hpp. Throws config::ConfigError.
World load_world_file(const std::string& file);

/// What --craned-world took from a file.
struct CranedWorld {
  bool has_mount = false;     ///< drivers.range_scanners[i].mount was there
  double trolley_x0_m = 0.0;  ///< world.initial_state.x_m
};
/// Adds the `world:` of a craned configuration (or of a scenario or a world
/// file: the sim drivers' reader, so tick_s, history_s, initial_state are
/// allowed) to world.layout: its obstacles, and its hall (an error when
/// world already has one). When the file has drivers.range_scanners[i].mount,
/// the scanner's pose becomes that mount relative to the trolley.
CranedWorld add_craned_world(const std::string& file, World& world);

/// Faults applied to one telegram.
struct TelegramFaults {
  bool bad_status = false;  ///< device status "0 1"
  int count_error = 0;      ///< added to the announced count (the values stay)
};

/// Time of scan number `index`: index / frequency, seconds after the world's epoch.
double scan_time_s(const World& world, std::uint64_t index);

/// Ranges in mm (0 = no echo) of scan number `index`.
std::vector<std::uint32_t> simulate_ranges_mm(const World& world, std::uint64_t index,
                                              std::mt19937& rng);

/// The payload (no STX/ETX) of `sSN LMDscandata` (or `sRA` when polled).
std::string encode_scandata(const World& world, const std::vector<std::uint32_t>& ranges_mm,
                            std::uint32_t telegram_counter, std::uint32_t scan_counter,
                            std::uint32_t time_us, const TelegramFaults& faults,
                            const char* type = "sSN");

/// A telegram's beam geometry in its own units.
struct TelegramGeometry {
  std::int32_t start_angle_e4 = 0;  ///< first beam, 1/10000 deg, scanner x axis at +90 deg
  std::uint32_t step_e4 = 0;        ///< angular step, 1/10000 deg
  double frequency_hz = 25.0;       ///< scan frequency (informative in the telegram)
  bool rssi = false;                ///< append an 8-bit RSSI1 channel (200 per echo)
};

/// As above, with the geometry given (sick-sim --replay: a recording's scans).
std::string encode_scandata(const TelegramGeometry& geometry,
                            const std::vector<std::uint32_t>& ranges_mm,
                            std::uint32_t telegram_counter, std::uint32_t scan_counter,
                            std::uint32_t time_us, const TelegramFaults& faults,
                            const char* type = "sSN");

}  // namespace craned::sicksim
