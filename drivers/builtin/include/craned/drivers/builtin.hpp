// The table of drivers built into craned:
//
//   kind           type             driver
//   swing_sensor   sim              sim::SimEncoder       (needs the simulated world)
//   range_scanner  sim              sim::SimLidar         (needs the simulated world)
//   trolley_drive  sim              sim::SimDrive         (needs the simulated world)
//   trolley_drive  canopen_cia402   CiA 402 drive over SocketCAN   (if built)
//   swing_sensor   canopen_cia406   CiA 406 encoder over SocketCAN (if built)
//   range_scanner  sick_cola        SICK LMS1xx/TiM5xx, CoLa A     (if built)
//
// Threads: start-up only.
#pragma once

#include <memory>

#include "craned/drivers/registry.hpp"
#include "craned/drivers/sim/world.hpp"

namespace craned::drivers {

/// Adds the built-in drivers to `registry`. The "sim" drivers all share
/// `world`; with world == nullptr they are still listed, and making one throws
/// DriverLoadError (the configuration has no `world:` section).
/// `loop_period_s` is the control loop's period (loop.period_s): the hardware
/// drive checks its stall timeouts against it (the sim drive takes it from
/// the world's crane).
void register_builtin_drivers(DriverRegistry& registry, std::shared_ptr<sim::SimWorld> world,
                              double loop_period_s);

/// True when the CANopen / SICK drivers are part of this build.
bool have_canopen_drivers();
bool have_sick_drivers();

}  // namespace craned::drivers
