// Reproducible noise for the simulated sensors: a counter-based generator,
// so the value for sample k depends only on (seed, stream, k), not on how
// often or in which order the drivers were read. splitmix64 hashing and the
// Box-Muller transform. RT: pure arithmetic, no state, no allocation.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace craned::drivers::sim {

inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Uniform in (0, 1), never exactly 0 or 1.
inline double uniform01(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  const std::uint64_t h = splitmix64(seed ^ splitmix64(stream ^ splitmix64(index)));
  return (static_cast<double>(h >> 11) + 0.5) * (1.0 / 9007199254740992.0);  // 2^53
}

/// Standard normal (mean 0, standard deviation 1).
inline double gaussian(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  const double u1 = uniform01(seed, stream, 2 * index);
  const double u2 = uniform01(seed, stream, 2 * index + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace craned::drivers::sim
