// sick-sim's world and telegram encoder: circles (a person is a circle of
// radius 0.25 m), axis-aligned boxes and optional hall walls seen by a 2D
// scanner at a pose, encoded as the CoLa A
// `sSN LMDscandata` telegram an LMS1xx sends. Pure: time is the scan index.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace craned::sicksim {

struct Circle {
  double x_m = 0.0, y_m = 0.0, radius_m = 0.25;
  double vx_mps = 0.0, vy_mps = 0.0;  ///< moving obstacles go in a straight line
  double appear_s = 0.0;              ///< present from this time ...
  double disappear_s = 1e300;         ///< ... until this one
};

/// An axis-aligned box (craned's sim world `shape: box`), present from
/// appear_s to disappear_s (time = scan index / frequency).
struct Box {
  double x_m = 0.0, y_m = 0.0;          ///< centre at appear_s
  double length_m = 0.4, width_m = 0.4;  ///< extent in x, extent in y
  double vx_mps = 0.0, vy_mps = 0.0;
  double appear_s = 0.0;
  double disappear_s = 1e300;
};

/// Walls all round (the scanner is inside): a beam always ends on one.
struct Hall {
  double x_min_m = 0.0, x_max_m = 0.0, y_min_m = 0.0, y_max_m = 0.0;
};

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
};

struct World {
  ScannerModel scanner;
  std::vector<Circle> circles;
  std::vector<Box> boxes;
  bool has_hall = false;
  Hall hall;
};

/// Faults applied to one telegram.
struct TelegramFaults {
  bool bad_status = false;  ///< device status "0 1"
  int count_error = 0;      ///< added to the announced count (the values stay)
};

/// Ranges in mm (0 = no echo) of scan number `index` (time = index / frequency).
std::vector<std::uint32_t> simulate_ranges_mm(const World& world, std::uint64_t index,
                                              std::mt19937& rng);

/// The payload (no STX/ETX) of `sSN LMDscandata` (or `sRA` when polled).
std::string encode_scandata(const World& world, const std::vector<std::uint32_t>& ranges_mm,
                            std::uint32_t telegram_counter, std::uint32_t scan_counter,
                            std::uint32_t time_us, const TelegramFaults& faults,
                            const char* type = "sSN");

}  // namespace craned::sicksim
