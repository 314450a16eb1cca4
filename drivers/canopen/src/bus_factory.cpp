#include "craned/drivers/canopen/bus_factory.hpp"

#include "craned/drivers/canopen/cia402_drive.hpp"
#include "craned/drivers/canopen/cia406_encoder.hpp"
#include "craned/drivers/canopen/factory.hpp"
#include "craned/drivers/canopen/socketcan.hpp"

namespace craned::drivers::canopen {

BusFactory socketcan_factory() {
  return [](const std::string& iface,
            std::span<const std::uint16_t> rx_ids) -> std::unique_ptr<CanBus> {
    SocketCanOptions o;
    o.rx_ids = rx_ids;
    o.error_frames = true;
    return SocketCanBus::open(iface, o);
  };
}

DriverEnvironment real_environment() {
  return {socketcan_factory(), monotonic_now_ns};
}

std::unique_ptr<craned::drivers::TrolleyDrive> make_cia402_drive() {
  return std::make_unique<Cia402Drive>(real_environment());
}

std::unique_ptr<craned::drivers::SwingAngleSensor> make_cia406_encoder() {
  return std::make_unique<Cia406Encoder>(real_environment());
}

}  // namespace craned::drivers::canopen
