// A complete control loop on the simulated crane for tests: the default
// configuration (config/craned.yaml, edited by the test), the sim drivers,
// the real SafetyCycle and ControlLoop, stepped in simulated time.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "craned/daemon/clock.hpp"
#include "craned/daemon/control_loop.hpp"
#include "craned/daemon/daemon_system.hpp"
#include "craned/drivers/sim/drive.hpp"
#include "craned/drivers/sim/encoder.hpp"
#include "craned/drivers/sim/hoist_encoder.hpp"
#include "craned/drivers/sim/lidar.hpp"
#include "test_config.hpp"

namespace craned::daemon::testing {

/// Noise-free sensors, so that a run is comparable with crane-scenario's
/// ideal measurements; every new scan taken at a cycle's time.
inline void make_ideal_sensors(YAML::Node& root) {
  YAML::Node d = root["drivers"];
  d["swing_sensor"]["parameters"]["noise_std_rad"] = 0.0;
  for (YAML::Node scanner : d["range_scanners"]) {
    scanner["parameters"]["range_noise_std_m"] = 0.0;
    scanner["parameters"]["scan_period_s"] = 0.05;
  }
  d["trolley_drive"]["parameters"]["position_noise_std_m"] = 0.0;
  d["trolley_drive"]["parameters"]["velocity_noise_std_mps"] = 0.0;
}

/// craned starts latched in FAULT unless startup.armed: armed, in IDLE,
/// without the demo's GOTO (a test that sends its own commands).
inline void armed_without_goto(YAML::Node& root) {
  root["startup"] = YAML::Node(YAML::NodeType::Map);
  root["startup"]["armed"] = true;
}

class LoopRig {
 public:
  /// `edit_crane`: edits the crane file's tree (after the learned model was
  /// written for the unedited one).
  explicit LoopRig(const std::function<void(YAML::Node&)>& edit = {},
                   const std::string& crane_file = "config/crane.yaml",
                   const std::function<void(YAML::Node&)>& edit_crane = {})
      : fixture_(crane_file) {
    if (edit) edit(fixture_.root());
    if (edit_crane) edit_crane(fixture_.crane());
    config_ = fixture_.load();
    system_ = build_system(config_);
    channels_ = std::make_unique<dds::RtChannels>();
    telemetry_ = std::make_unique<TelemetryQueue>();
    system_.world->start(0);
    activate(0);
    loop_ = std::make_unique<ControlLoop>(config_, system_, *channels_, *telemetry_);
    loop_->start(0);
  }

  void activate(TimeNs now) {
    system_.swing_sensor->activate(now);
    for (auto& scanner : system_.range_scanners) scanner->activate(now);
    system_.trolley_drive->activate(now);
    if (system_.rope_length_sensor) system_.rope_length_sensor->activate(now);
  }

  TimeNs period_ns() const { return drivers::from_seconds(config_.loop.period_s); }

  /// One cycle at the next period; records and events are collected.
  bool step() {
    const bool running = loop_->step(now_);
    now_ += period_ns();
    drain();
    return running;
  }
  /// The loop is not called for `gap_ns` (a stalled thread, SIGSTOP): the
  /// world and the drivers go on, the next step() comes that much later.
  void skip(TimeNs gap_ns) { now_ += gap_ns; }
  /// Steps until `done(last record)` or `max_cycles`; returns whether done.
  bool step_until(const std::function<bool(const CycleRecord&)>& done, int max_cycles) {
    for (int i = 0; i < max_cycles; ++i) {
      step();
      if (!records_.empty() && done(records_.back())) return true;
    }
    return false;
  }
  void drain() {
    CycleRecord r;
    while (telemetry_->try_pop(r)) records_.push_back(r);
    dds::EventRecord e;
    while (channels_->events.try_pop(e)) events_.push_back(e);
    dds::StateRecord s;
    while (channels_->state.try_pop(s)) states_.push_back(s);
  }
  /// Forgets what was collected (a long run keeps only the newest cycle).
  void clear_collected() {
    records_.clear();
    events_.clear();
    states_.clear();
  }
  bool has_event(dds::EventKind kind) const {
    for (const auto& e : events_) {
      if (e.kind == kind) return true;
    }
    return false;
  }

  ControlLoop& loop() { return *loop_; }
  DaemonSystem& system() { return system_; }
  DaemonConfig& config() { return config_; }
  dds::RtChannels& channels() { return *channels_; }
  TelemetryQueue& telemetry() { return *telemetry_; }
  drivers::sim::SimEncoder& encoder() {
    return dynamic_cast<drivers::sim::SimEncoder&>(*system_.swing_sensor);
  }
  /// Scanner i of drivers.range_scanners (0: front, 1: rear in config/craned.yaml).
  drivers::sim::SimLidar& lidar(std::size_t i = 0) {
    return dynamic_cast<drivers::sim::SimLidar&>(*system_.range_scanners.at(i));
  }
  /// The same fault in every scanner (all of them stale: no perception at all).
  void fault_all_lidars(drivers::sim::SensorFault fault) {
    for (std::size_t i = 0; i < system_.range_scanners.size(); ++i) lidar(i).inject_fault(fault);
  }
  /// hoist.sensor's simulated drum encoder (a configuration with one).
  drivers::sim::SimHoistEncoder& hoist_encoder() {
    return dynamic_cast<drivers::sim::SimHoistEncoder&>(*system_.rope_length_sensor);
  }
  drivers::sim::SimDrive& drive() {
    return dynamic_cast<drivers::sim::SimDrive&>(*system_.trolley_drive);
  }
  const std::vector<CycleRecord>& records() const { return records_; }
  const std::vector<dds::EventRecord>& events() const { return events_; }
  const std::vector<dds::StateRecord>& states() const { return states_; }
  TimeNs now() const { return now_; }
  const State& truth() const { return system_.world->state(); }

 private:
  ConfigFixture fixture_;
  DaemonConfig config_;
  DaemonSystem system_;
  std::unique_ptr<dds::RtChannels> channels_;
  std::unique_ptr<TelemetryQueue> telemetry_;
  std::unique_ptr<ControlLoop> loop_;
  TimeNs now_ = 0;
  std::vector<CycleRecord> records_;
  std::vector<dds::EventRecord> events_;
  std::vector<dds::StateRecord> states_;
};

}  // namespace craned::daemon::testing
