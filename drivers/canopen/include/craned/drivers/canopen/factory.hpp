// Factories for the CANopen drivers (SocketCAN, real time), used by the
// driver registry.
#pragma once

#include <memory>

#include "craned/drivers/driver.hpp"

namespace craned::drivers::canopen {

/// `loop_period_s`: the control loop's period (the drive's stall timeouts are checked against it).
std::unique_ptr<craned::drivers::TrolleyDrive> make_cia402_drive(double loop_period_s);
std::unique_ptr<craned::drivers::SwingAngleSensor> make_cia406_encoder(double loop_period_s);

}  // namespace craned::drivers::canopen
