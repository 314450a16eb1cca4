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

DriverEnvironment real_environment(double loop_period_s) {
  return {socketcan_factory(), monotonic_now_ns, loop_period_s};
}

std::unique_ptr<craned::drivers::TrolleyDrive> make_cia402_drive(double loop_period_s) {
  return std::make_unique<Cia402Drive>(real_environment(loop_period_s));
}

std::unique_ptr<craned::drivers::SwingAngleSensor> make_cia406_encoder(double loop_period_s) {
  return std::make_unique<Cia406Encoder>(real_environment(loop_period_s));
}

}  // namespace craned::drivers::canopen
