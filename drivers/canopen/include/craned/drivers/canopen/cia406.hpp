// CiA 406 encoder: position value (0x6004) in counts to a swing angle in rad,
// and the plausibility check on its rate of change. RT-safe.
#pragma once

#include <cstdint>

#include "craned/drivers/types.hpp"

namespace craned::drivers::canopen {

inline constexpr std::uint16_t kObjStepsPerRevolution = 0x6001;
inline constexpr std::uint16_t kObjTotalRange = 0x6002;
inline constexpr std::uint16_t kObjPositionValue = 0x6004;
inline constexpr std::uint16_t kObjCyclicTimer = 0x6200;

struct EncoderScaling {
  std::uint32_t steps_per_rev = 4096;
  /// The position value wraps modulo this (single-turn: steps_per_rev).
  std::uint32_t total_range = 4096;
  std::uint32_t zero_offset_counts = 0;  ///< position value with the rope hanging still
  int direction = 1;                     ///< -1 when counts grow with the payload to -x

  /// Angle of the position value `raw` (a U32 or an I32 widened), taken
  /// modulo total_range and wrapped to half a range either side of the zero offset.
  double angle_rad(std::int64_t raw) const;
  /// Inverse (for the simulator): the position value of `theta_rad`.
  std::uint32_t counts(double theta_rad) const;
};

/// Rejects a sample whose angle moved more than max_rate_radps * dt +
/// tolerance_rad from the previous sample (whatever that one was). A spike
/// therefore invalidates two samples (in and out); a genuine step one.
/// The tolerance covers quantisation and frames that arrive bunched.
class RatePlausibility {
 public:
  explicit RatePlausibility(double max_rate_radps = 10.0, double tolerance_rad = 0.0)
      : max_rate_radps_(max_rate_radps), tolerance_rad_(tolerance_rad) {}
  void reset() { have_prev_ = false; }
  /// True when the sample is plausible. Also false for a stamp that is not
  /// after the previous one.
  bool check(TimeNs stamp_ns, double theta_rad);

 private:
  double max_rate_radps_;
  double tolerance_rad_;
  bool have_prev_ = false;
  TimeNs prev_ns_ = 0;
  double prev_rad_ = 0.0;
};

}  // namespace craned::drivers::canopen
