#include "craned/drivers/builtin.hpp"

#include "craned/drivers/replay/replay_drivers.hpp"
#include "craned/drivers/sim/drive.hpp"
#include "craned/drivers/sim/encoder.hpp"
#include "craned/drivers/sim/hoist_encoder.hpp"
#include "craned/drivers/sim/lidar.hpp"

#ifdef CRANED_HAVE_CANOPEN
#include "craned/drivers/canopen/factory.hpp"
#endif
#ifdef CRANED_HAVE_SICK
#include "craned/drivers/sick/factory.hpp"
#endif

namespace craned::drivers {
namespace {

// A factory for a sim driver of type T sharing `world`.
template <typename T, typename Base>
std::function<std::unique_ptr<Base>()> sim_factory(std::shared_ptr<sim::SimWorld> world,
                                                   DriverKind kind) {
  return [world = std::move(world), kind]() -> std::unique_ptr<Base> {
    if (!world) {
      throw DriverLoadError(
          std::string(to_string(kind)) +
          " type 'sim' needs the simulated world: the configuration has no `world:` section");
    }
    return std::make_unique<T>(world);
  };
}

}  // namespace

void register_builtin_drivers(DriverRegistry& registry, std::shared_ptr<sim::SimWorld> world,
                              double loop_period_s) {
  registry.add_swing_sensor(
      "sim", sim_factory<sim::SimEncoder, SwingAngleSensor>(world, DriverKind::kSwingSensor));
  registry.add_range_scanner(
      "sim", sim_factory<sim::SimLidar, RangeScanner>(world, DriverKind::kRangeScanner));
  registry.add_trolley_drive(
      "sim", sim_factory<sim::SimDrive, TrolleyDrive>(world, DriverKind::kTrolleyDrive));
  registry.add_rope_length_sensor("sim", sim_factory<sim::SimHoistEncoder, RopeLengthSensor>(
                                             world, DriverKind::kRopeLengthSensor));
  // A recording's samples (craned --record) on the sim clock.
  registry.add_swing_sensor("replay", [] { return std::make_unique<replay::ReplaySwingSensor>(); });
  registry.add_range_scanner("replay",
                             [] { return std::make_unique<replay::ReplayRangeScanner>(); });
  registry.add_trolley_drive("replay",
                             [] { return std::make_unique<replay::ReplayTrolleyDrive>(); });
#ifdef CRANED_HAVE_CANOPEN
  registry.add_trolley_drive("canopen_cia402",
                             [loop_period_s] { return canopen::make_cia402_drive(loop_period_s); });
  registry.add_swing_sensor(
      "canopen_cia406", [loop_period_s] { return canopen::make_cia406_encoder(loop_period_s); });
#else
  (void)loop_period_s;
#endif
#ifdef CRANED_HAVE_SICK
  registry.add_range_scanner("sick_cola", [] { return sick::make_sick_cola_scanner(); });
#endif
}

bool have_canopen_drivers() {
#ifdef CRANED_HAVE_CANOPEN
  return true;
#else
  return false;
#endif
}

bool have_sick_drivers() {
#ifdef CRANED_HAVE_SICK
  return true;
#else
  return false;
#endif
}

}  // namespace craned::drivers
