// Factories for the CANopen drivers (SocketCAN, real time), used by the
// driver registry.
#pragma once

#include <memory>

#include "craned/drivers/driver.hpp"

namespace craned::drivers::canopen {

std::unique_ptr<craned::drivers::TrolleyDrive> make_cia402_drive();
std::unique_ptr<craned::drivers::SwingAngleSensor> make_cia406_encoder();

}  // namespace craned::drivers::canopen
