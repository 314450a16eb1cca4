#include "craned/drivers/canopen/sim/sim_encoder.hpp"

namespace craned::drivers::canopen::sim {

SimCia406Encoder::SimCia406Encoder(CanBus& bus, const SimEncoderConfig& config)
    : SimNode(bus, config.node), cfg_(config) {
  od_.set(0x1000, 0, 0x00010196);  // CiA 406 single-turn encoder
  od_.add(kObjStepsPerRevolution, 0, cfg_.scaling.steps_per_rev, 4, Access::kRead);
  od_.add(kObjTotalRange, 0, cfg_.scaling.total_range, 4, Access::kRead);
  od_.add(kObjPositionValue, 0, cfg_.scaling.counts(0.0), 4, Access::kRead, true);
  od_.add(kObjCyclicTimer, 0, 0, 2);
  add_tpdo(1, {0x60040020}, 254, 0);
}

void SimCia406Encoder::on_od_write(std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                                   TimeNs now) {
  (void)sub;
  // The cyclic timer is TPDO1's event timer.
  if (index == kObjCyclicTimer) {
    od_.set(0x1800, 5, value);
    emit(now, "\"event\":\"cyclic-timer\",\"ms\":" + std::to_string(value));
  }
}

void SimCia406Encoder::set_angle(double theta_rad, TimeNs now) {
  (void)now;
  theta_rad_ = theta_rad;
  od_.set(kObjPositionValue, 0, cfg_.scaling.counts(theta_rad_ + jump_rad_));
}

}  // namespace craned::drivers::canopen::sim
