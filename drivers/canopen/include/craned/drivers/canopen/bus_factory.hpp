// How a CANopen driver gets its bus and its start-up clock. The factories in
// factory.hpp use SocketCAN and CLOCK_MONOTONIC; tests pass a virtual network.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <string>

#include "craned/drivers/canopen/can_bus.hpp"
#include "craned/drivers/canopen/sdo.hpp"

namespace craned::drivers::canopen {

/// Opens a bus on `iface` receiving exactly `rx_ids` and the error frames.
/// Throws std::runtime_error when it cannot.
using BusFactory = std::function<std::unique_ptr<CanBus>(const std::string& iface,
                                                         std::span<const std::uint16_t> rx_ids)>;

BusFactory socketcan_factory();

struct DriverEnvironment {
  BusFactory open_bus;
  Clock clock;  ///< real time for the blocking start-up (monotonic ns)
  /// The control loop's period, s: the drive's stall timeouts are checked
  /// against it at configure (0: unknown, configure() refuses).
  double loop_period_s = 0.0;
};

DriverEnvironment real_environment(double loop_period_s);

}  // namespace craned::drivers::canopen
