// One safety-supervised control period, shared by crane-scenario (simulated
// time) and the daemon's real-time loop: obstacle filter -> danger zone ->
// supervisor -> the nominal or the braking controller -> trolley force.
//
//   auto cycle = craned::safety::load_safety_cycle(crane, controllers, "mpc", "optimal", settings);
//   each period:  CycleOutput out = cycle->step(input);   // apply out.force_n for one period
//
// Construction (start-up, allocates, may throw) builds both controllers on a
// learned model; load_safety_cycle() (craned_safety_offline,
// craned/safety/offline/learned_model_io.hpp) loads the model file first,
// refusing one learned for another crane or other controller settings.
// step() is allocation-free, lock-free and does no I/O; time comes only from
// CycleInput::t_s. This library (craned_safety) does no file I/O at all.
//
// Threads: construct at start-up; step() from the real-time thread only.
#pragma once

#include <memory>
#include <string>

#include "craned/controllers/controller.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"
#include "craned/safety/danger_zone.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/obstacle_tracker.hpp"
#include "craned/safety/safety_config.hpp"
#include "craned/safety/supervisor.hpp"

namespace craned::safety {

struct CycleInput {
  double t_s = 0.0;              ///< cycle time (the caller's clock)
  State state = State::Zero();   ///< measured [x, v, theta, theta_dot]
  ObstacleMeasurement obstacle;  ///< nearest obstacle in the payload's corridor
  Commands commands;             ///< one-shot commands of this cycle
  bool fault = false;            ///< a fault input (drive, sensor staleness, ...), level
};

struct CycleOutput {
  /// The command to hold for the next period, of kind command_kind: the
  /// trolley force (N), or with a speed-controlled drive (crane.drive.mode
  /// velocity) the drive's speed setpoint (m/s; 0 when idle: the drive holds).
  double force_n = 0.0;
  CommandKind command_kind = CommandKind::kForce;
  Mode mode = Mode::kIdle;
  Actuation actuation = Actuation::kNone;
  BrakeReason reason = BrakeReason::kNone;
  bool braking_started = false;  ///< the braking decision was taken this cycle

  double x_d_m = 0.0;                  ///< predicted braking reach used in the zone
  double predicted_stop_time_s = 0.0;  ///< state model: time to rest; velocity model: 0
  double predicted_reach_m =
      0.0;                     ///< x + l sin(theta) + x_d: furthest payload centre if braking now
  bool in_envelope = true;     ///< state model: the state is inside its learned envelope
  double zone_length_m = 0.0;  ///< L (from the trolley position x)

  bool obstacle_present = false;       ///< a tracked obstacle
  double obstacle_distance_m = 0.0;    ///< filtered d, from x to its nearest point
  double obstacle_velocity_mps = 0.0;  ///< filtered, world frame
  bool obstacle_gated = false;         ///< this cycle's measurement was rejected as a jump
  double v_rel_mps = 0.0;              ///< trolley velocity - obstacle velocity

  bool has_target = false;
  double target_m = 0.0;
  bool controller_ok = true;  ///< the active controller's StepInfo::ok
  int qp_iterations = 0;      ///< of the active controller's step
  EventList events;           ///< this cycle's supervisor events
};

class SafetyCycle {
 public:
  /// Builds the controllers with make_*_controller and the predictor from
  /// `model`. Throws std::invalid_argument (unknown kind), or
  /// config::ConfigError when model == state and `model` has no state grid.
  SafetyCycle(const CraneParams& crane, std::shared_ptr<const ControllersConfig> controllers,
              const std::string& normal_kind, const std::string& braking_kind,
              const SafetySettings& settings, LearnedModel model);

  /// The fingerprints a model must carry for these settings.
  static ModelFingerprints expected_fingerprints(const CraneParams& crane,
                                                 const ControllersConfig& controllers,
                                                 const std::string& normal_kind,
                                                 const std::string& braking_kind);

  /// One control period. Allocation-free.
  CycleOutput step(const CycleInput& in);

  Mode mode() const { return supervisor_.mode(); }
  /// Before the first step: the supervisor starts latched in FAULT
  /// (Supervisor::start_latched; the daemon does, unless startup.armed).
  void start_latched() {
    supervisor_.start_latched();
    braking_start_pending_ = true;  // the braking controller holds it from the first step
  }
  const LearnedModel& model() const { return model_; }
  const SafetySettings& settings() const { return settings_; }
  const CraneParams& crane() const { return crane_; }

 private:
  CraneParams crane_;
  std::shared_ptr<const ControllersConfig> controllers_config_;
  SafetySettings settings_;
  LearnedModel model_;
  std::unique_ptr<NominalController> nominal_;
  std::unique_ptr<Controller> braking_;
  DangerZone zone_;
  ObstacleTracker tracker_;
  Supervisor supervisor_;
  SupervisorOutput sup_out_;
  Actuation last_actuation_ = Actuation::kNone;  // for IDLE's hold
  bool arrived_ = false;                         // the nominal controller's at_rest, last step
  bool braking_start_pending_ = false;           // started latched: start braking at the first step
};

}  // namespace craned::safety
