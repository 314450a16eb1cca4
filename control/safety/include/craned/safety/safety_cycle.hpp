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
// Both directions of travel. The caller measures both corridors on every
// cycle (CycleInput::obstacles[side], side 0 = towards +x, 1 = towards -x,
// with distance_m measured along that direction) and says whether some
// usable scanner covers each (CycleInput::covered). Each side has its own
// tracker (world frame), so an obstacle in either corridor stays tracked
// whatever the crane does. Which side can brake the crane is chosen from
// the commanded motion, never from the sign of a noisy speed:
//   * MOVING: the side of the target (sign of target - x; kept while
//     |target - x| <= kTargetDeadbandM, e.g. on the final approach);
//   * and any side the trolley actually moves towards: side d is "moving"
//     once d v > kMovingOnMps and stops being so only when d v < kMovingOffMps
//     (hysteresis far above speed noise; an overshoot is watched too).
// For a watched side the zone, the braking reach and the relative speed are
// computed in that side's frame (the state mirrored: d v, d theta,
// d theta_dot), and the side with the least margin d - L drives the
// supervisor. A watched side that is not covered brakes the crane
// (BrakeReason::kUncovered); a GOTO towards a side that is not covered is
// refused.
// HOLDING: the way to the target is clear when the corridor towards it is
// covered and has been clear for clear_time_s: no obstacle, or d >
// L_cruise + clear_hysteresis_m, L_cruise the zone at v_max (so the zone of
// the new motion fits whatever speed it reaches: it would not brake again at
// once). RESUME and auto_resume need it for the present target, a GOTO for
// its own target (a GOTO away from the obstacle is accepted, towards it
// refused with the reason).
//
// Threads: construct at start-up; step() from the real-time thread only.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include "craned/controllers/controller.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"
#include "craned/safety/danger_zone.hpp"
#include "craned/safety/learned_model.hpp"
#include "craned/safety/lookahead.hpp"
#include "craned/safety/obstacle_tracker.hpp"
#include "craned/safety/safety_config.hpp"
#include "craned/safety/supervisor.hpp"

namespace craned::safety {

/// Side 0: the corridor towards +x; side 1: towards -x.
inline constexpr int kSides = 2;
inline constexpr int side_index(int direction) {
  return direction < 0 ? 1 : 0;
}
inline constexpr double side_sign(int side) {
  return side == 1 ? -1.0 : 1.0;
}
/// "+x" / "-x".
const char* side_name(int side);

inline constexpr double kMovingOnMps = 0.01;    ///< d v above this: moving towards d
inline constexpr double kMovingOffMps = 0.003;  ///< ... until d v falls below this
inline constexpr double kTargetDeadbandM = 0.005;

struct CycleInput {
  double t_s = 0.0;             ///< cycle time (the caller's clock)
  State state = State::Zero();  ///< measured [x, v, theta, theta_dot]
  /// The nearest obstacle in each corridor; distance_m along that side's
  /// direction (positive ahead of the trolley in it).
  std::array<ObstacleMeasurement, kSides> obstacles{};
  /// Some usable scanner covers that side's corridor out to the look-ahead.
  /// Never assumed: false unless the caller says so.
  std::array<bool, kSides> covered{};
  Commands commands;   ///< one-shot commands of this cycle
  bool fault = false;  ///< a fault input (drive, sensor staleness, ...), level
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

  /// Predicted braking reach used in the zone: the larger of braking now and
  /// braking at the next cycle after any force of this period (lookahead.hpp).
  double x_d_m = 0.0;
  double predicted_stop_time_s = 0.0;  ///< state model: time to rest (as x_d_m); velocity model: 0
  /// x + l sin(theta) + x_d: the furthest payload centre if braking starts
  /// now or at the next cycle.
  double predicted_reach_m = 0.0;
  bool in_envelope = true;         ///< the state is inside the predictor's learned envelope
  std::uint8_t envelope_exit = 0;  ///< EnvelopeExit bits (state_predictor.hpp), 0 inside
  int prediction_region = -1;      ///< state model: region of the envelope (monitor margins)
  double zone_length_m = 0.0;      ///< L (from the trolley position x)

  /// The obstacle of the side watched (the one driving the supervisor while
  /// moving, else the last direction of travel):
  int obstacle_side = 0;               ///< side_index
  int travel_side = 0;                 ///< the side of the commanded (else last) motion
  bool obstacle_present = false;       ///< a tracked obstacle
  double obstacle_distance_m = 0.0;    ///< filtered d, from x to its nearest point, along the side
  double obstacle_velocity_mps = 0.0;  ///< filtered, world frame (+x)
  /// Both corridors, every cycle.
  struct Side {
    bool present = false;
    double distance_m = 0.0;    ///< along the side's direction
    double velocity_mps = 0.0;  ///< world frame (+x)
    bool covered = false;
    bool watched = false;      ///< this side can brake the crane now
    bool clear = false;        ///< covered and clear (d > L_cruise + hysteresis), now
    double clear_for_s = 0.0;  ///< how long it has been clear
  };
  std::array<Side, kSides> sides{};
  bool obstacle_gated = false;  ///< this cycle's measurement was rejected as a jump
  double v_rel_mps = 0.0;       ///< trolley velocity - obstacle velocity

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
  /// The state predictor's region margins are widened through this (the
  /// stop-performance monitor; nullptr for a velocity-only model). From the
  /// thread that calls step().
  StatePredictor* state_predictor() { return model_.state ? &*model_.state : nullptr; }
  /// The predictor in use is the state model (safe_distance.model: state).
  bool uses_state_model() const { return settings_.safe_distance.model == PredictorKind::kState; }
  /// EnvelopeExit bits of `s` for the predictor in use (0: inside; the
  /// velocity model's envelope is |v| <= its v_max). The same test that sets
  /// CycleOutput::in_envelope, before step(). Allocation-free.
  std::uint8_t envelope_exit(const State& s) const;
  const SafetySettings& settings() const { return settings_; }
  const CraneParams& crane() const { return crane_; }
  /// The trolley's travel limits, handed to the nominal controller
  /// (NominalController::set_travel_limits: "fast" keeps every predicted
  /// position inside them, "mpc" and "ua" ignore them). At start-up, before
  /// step(); throws std::invalid_argument naming both values unless they are
  /// finite with x_min_m < x_max_m.
  void set_travel_limits(double x_min_m, double x_max_m);
  /// What set_travel_limits gave: {x_min_m, x_max_m}; unlimited (-inf, +inf)
  /// until then.
  std::pair<double, double> travel_limits() const { return travel_limits_; }
  /// The position frame changed (a homing referenced the trolley anew): the
  /// last target lies in the old frame, so IDLE's hold (which keeps stepping
  /// the controller of the last manoeuvre) must not drive towards it. From
  /// the next step() on, IDLE holds the trolley where it is then (the normal
  /// controller started on a target at the measured x), until the next
  /// GOTO. RT, allocation-free; the loop calls it in the cycle the frame
  /// changes.
  void hold_where_it_is() { hold_here_pending_ = true; }

 private:
  CraneParams crane_;
  std::shared_ptr<const ControllersConfig> controllers_config_;
  SafetySettings settings_;
  LearnedModel model_;
  std::unique_ptr<NominalController> nominal_;
  std::unique_ptr<Controller> braking_;
  DangerZone zone_;
  OnePeriodLookahead lookahead_;  // the zone's reach if braking starts one period later
  struct SideZone {
    double x_d_m, stop_time_s, v_rel_mps;
    bool in_envelope;
    std::uint8_t envelope_exit;  // EnvelopeExit bits, 0 inside
    int region;                  // state model: the envelope region (monitor margins); else -1
    Zone zone;
  };
  SideZone side_zone(int side, const State& s, double obstacle_velocity_mps) const;

  /// Is the way to `target_m` clear (HOLDING)? Sets `why` when not.
  bool way_clear(double target_m, double x_m, const CycleOutput& out, RefusalInfo& why) const;

  std::array<ObstacleTracker, kSides> trackers_;
  std::array<bool, kSides> moving_towards_{};
  int commanded_side_ = -1;  // MOVING: the target's side; -1 none yet
  int travel_side_ = 0;      // the last side travelled towards
  std::array<double, kSides> clear_since_s_{-1.0, -1.0};
  std::array<double, kSides> zone_cruise_m_{};  // L at v_max per side
  Supervisor supervisor_;
  SupervisorOutput sup_out_;
  Actuation last_actuation_ = Actuation::kNone;  // for IDLE's hold
  bool hold_here_pending_ = false;               // hold_where_it_is()
  bool arrived_ = false;                         // the nominal controller's at_rest, last step
  std::pair<double, double> travel_limits_{-std::numeric_limits<double>::infinity(),
                                           std::numeric_limits<double>::infinity()};
  bool braking_start_pending_ = false;  // started latched: start braking at the first step
};

}  // namespace craned::safety
