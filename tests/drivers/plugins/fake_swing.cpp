// A driver plugin for the registry tests: a swing sensor that reports a
// constant angle read from its configuration (key theta_rad). With
// activate_delay_s its activate() blocks that long, like a device that takes
// its time to start (craned's CLI test of the first cycle's release).
#include <chrono>
#include <cstdint>
#include <cstring>
#include <thread>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/parameter_reader.hpp"
#include "craned/drivers/plugin.hpp"

namespace {

using namespace craned::drivers;

class FakeSwing final : public SwingAngleSensor {
 public:
  void configure(const DriverParameters& parameters) override {
    // The plugin parses its parameters with its own copy of the reader.
    craned::config::MapReader params = read_parameters(parameters);
    theta_ = params.number("theta_rad", craned::config::Range::closed(-1.0, 1.0));
    delay_s_ = params.number_or("activate_delay_s", 0.0, craned::config::Range::closed(0.0, 10.0));
    params.finish();
  }
  Result activate(TimeNs) override {
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_s_));
    active_ = true;
    return Result::success();
  }
  void deactivate(TimeNs) override { active_ = false; }
  SwingSample read(TimeNs now) override {
    SwingSample s;
    s.header.stamp_ns = now;
    s.header.sequence = ++sequence_;
    s.header.valid = active_;
    s.theta_rad = theta_;
    return s;
  }

 private:
  double theta_ = 0.0;
  double delay_s_ = 0.0;
  bool active_ = false;
  std::uint32_t sequence_ = 0;
};

}  // namespace

extern "C" std::uint32_t craned_driver_abi_version() {
  return kDriverAbiVersion;
}

extern "C" Driver* craned_driver_create(const char* kind) {
  if (std::strcmp(kind, "swing_sensor") == 0) return new FakeSwing;
  // Lies on purpose: a swing sensor when asked for a range scanner, so the
  // loader's kind check has something to catch.
  if (std::strcmp(kind, "range_scanner") == 0) return new FakeSwing;
  return nullptr;
}
