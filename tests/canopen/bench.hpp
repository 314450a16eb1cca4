// Test bench: the CANopen drivers against the simulated devices over the
// in-process virtual CAN network. Time is virtual: every wait of the
// drivers' blocking start-up advances it in 1 ms steps, stepping the devices
// and a point-mass trolley. Nothing sleeps.
#pragma once

#include <algorithm>
#include <memory>
#include <vector>

#include "craned/drivers/canopen/cia402_drive.hpp"
#include "craned/drivers/canopen/cia406_encoder.hpp"
#include "craned/drivers/canopen/sim/sim_drive.hpp"
#include "craned/drivers/canopen/sim/sim_encoder.hpp"
#include "craned/drivers/canopen/virtual_bus.hpp"

namespace craned::drivers::canopen::testing {

inline constexpr TimeNs kMs = 1'000'000;

inline DriveScaling test_scaling() {
  DriveScaling s;
  s.drum_radius_m = 0.05;
  s.gear_ratio = 10.0;
  s.rated_torque_nm = 0.5;
  s.counts_per_motor_rev = 4096;
  return s;
}

inline Cia402Config test_drive_config(std::int8_t mode = kModeCst) {
  Cia402Config c;
  c.interface = "vcan-test";
  c.node_id = 1;
  c.master_node_id = 127;
  c.mode = mode;
  c.scaling = test_scaling();
  c.max_torque_permille = 2000;
  c.max_velocity_mps = 0.5;
  c.csv_mass_kg = 25.0;
  return c;
}

inline Cia406Config test_encoder_config() {
  Cia406Config c;
  c.interface = "vcan-test";
  c.node_id = 2;
  c.scaling.steps_per_rev = 4096;
  c.scaling.total_range = 4096;
  c.scaling.zero_offset_counts = 1000;
  c.scaling.direction = 1;
  c.max_rate_radps = 5.0;
  c.cyclic_period_ms = 10;
  c.stale_ms = 100;
  return c;
}

struct Bench {
  VirtualCanNetwork net;
  VirtualCanEndpoint& devices = net.endpoint();  // the simulated nodes share one endpoint
  std::unique_ptr<sim::SimCia402Drive> sim_drive;
  std::unique_ptr<sim::SimCia406Encoder> sim_encoder;
  std::unique_ptr<sim::SimNode> bare_node;   // a node without a profile (node 1)
  VirtualCanEndpoint* driver_bus = nullptr;  // the endpoint the last opened driver uses
  std::vector<VirtualCanEndpoint*> driver_buses;
  // Point-mass trolley driven by the simulated drive.
  double mass_kg = 25.0;
  double x_m = 0.0;
  double v_mps = 0.0;
  double theta_rad = 0.0;
  bool devices_frozen = false;  // stop stepping the devices (a dead bus)

  Bench(bool with_drive = true, bool with_encoder = true, bool boot = true) {
    if (with_drive) {
      sim::SimDriveConfig dc;
      dc.node = 1;
      dc.scaling = test_scaling();
      sim_drive = std::make_unique<sim::SimCia402Drive>(devices, dc);
    }
    if (with_encoder) {
      sim::SimEncoderConfig ec;
      ec.node = 2;
      ec.scaling = test_encoder_config().scaling;
      sim_encoder = std::make_unique<sim::SimCia406Encoder>(devices, ec);
    }
    net.set_now(1'000 * kMs);
    net.idle = [this](TimeNs timeout) { advance(std::clamp<TimeNs>(timeout, 1, kMs)); };
    if (boot) boot_devices();
  }

  void boot_devices() {
    if (sim_drive) sim_drive->boot(net.now());
    if (sim_encoder) sim_encoder->boot(net.now());
    if (bare_node) bare_node->boot(net.now());
    pump();
  }

  DriverEnvironment env() {
    DriverEnvironment e;
    e.open_bus = [this](const std::string&, std::span<const std::uint16_t> ids) {
      VirtualCanEndpoint* raw = nullptr;
      auto bus = net.borrowed_endpoint(&raw);
      raw->set_filter(std::vector<std::uint16_t>(ids.begin(), ids.end()), true);
      driver_bus = raw;
      driver_buses.push_back(raw);
      return bus;
    };
    e.clock = [this] { return net.now(); };
    e.loop_period_s = 0.05;  // the cycles() below
    return e;
  }

  /// Delivers what the drivers sent to the devices.
  void pump() {
    CanFrame f;
    while (devices.receive(net.now(), f) == RxStatus::kFrame) {
      if (sim_drive) sim_drive->on_frame(f, net.now());
      if (sim_encoder) sim_encoder->on_frame(f, net.now());
      if (bare_node) bare_node->on_frame(f, net.now());
    }
  }

  /// Advances virtual time by `dt` in steps of at most 1 ms.
  void advance(TimeNs dt) {
    while (dt > 0) {
      const TimeNs step = std::min(dt, kMs);
      dt -= step;
      net.set_now(net.now() + step);
      if (devices_frozen) continue;
      pump();
      const double h = to_seconds(step);
      if (sim_drive) {
        v_mps += sim_drive->trolley_force_n() / mass_kg * h;
        x_m += v_mps * h;
        sim_drive->set_feedback(x_m, v_mps, net.now());
        sim_drive->step(net.now());
      }
      if (sim_encoder) {
        sim_encoder->set_angle(theta_rad, net.now());
        sim_encoder->step(net.now());
      }
      if (bare_node) bare_node->step(net.now());
      pump();
    }
  }

  TimeNs now() const { return net.now(); }

  /// Runs `cycles` 50 ms control cycles: advance, then drive.read().
  template <typename Fn>
  void cycles(int n, Fn&& per_cycle) {
    for (int i = 0; i < n; ++i) {
      advance(50 * kMs);
      per_cycle(now());
    }
  }

  /// Controlwords the driver sent in RPDO1, in order.
  std::vector<std::uint16_t> controlwords(std::uint8_t node = 1) const {
    std::vector<std::uint16_t> cws;
    for (const VirtualCanEndpoint* ep : driver_buses) {
      for (const CanFrame& f : ep->sent) {
        if (f.is_standard_data() && f.cob_id() == kCobRpdo1 + node && f.len >= 2) {
          cws.push_back(get_u16(&f.data[0]));
        }
      }
    }
    return cws;
  }
};

}  // namespace craned::drivers::canopen::testing
