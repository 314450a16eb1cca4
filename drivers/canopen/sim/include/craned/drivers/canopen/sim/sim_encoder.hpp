// Simulated CiA 406 encoder: reports the swing angle as its position value
// 0x6004 in TPDO1 every 0x6200 ms while operational.
#pragma once

#include "craned/drivers/canopen/cia406.hpp"
#include "craned/drivers/canopen/sim/object_dictionary.hpp"

namespace craned::drivers::canopen::sim {

struct SimEncoderConfig {
  std::uint8_t node = 2;
  EncoderScaling scaling;
};

class SimCia406Encoder final : public SimNode {
 public:
  SimCia406Encoder(CanBus& bus, const SimEncoderConfig& config);
  void set_angle(double theta_rad, TimeNs now);
  /// Adds `offset_rad` to every reported angle (an implausible jump).
  void set_jump(double offset_rad) { jump_rad_ = offset_rad; }

 private:
  void on_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, TimeNs now) override;
  SimEncoderConfig cfg_;
  double jump_rad_ = 0.0;
  double theta_rad_ = 0.0;
};

}  // namespace craned::drivers::canopen::sim
