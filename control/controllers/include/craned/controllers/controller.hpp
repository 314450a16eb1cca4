// The one interface every trolley controller implements: configured once,
// then stepped by the caller once per control period with the measured state
// and the time. Time always comes from the caller, so tests step cycles
// without sleeping.
//
// Threads: construction and configuration at start-up; start() and step()
// run inside the real-time cycle and must not allocate, lock or log.
#pragma once

#include <cstdint>

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned {

/// What a controller's step() returns, by the crane's drive mode
/// (CraneParams::drive): a trolley force for a torque-controlled drive
/// (CiA 402 CST), or a speed setpoint for a speed-controlled one (CSV).
enum class CommandKind : std::uint8_t {
  kForce,     ///< N
  kVelocity,  ///< m/s
};
inline CommandKind command_kind_for(const CraneParams& crane) {
  return crane.velocity_mode() ? CommandKind::kVelocity : CommandKind::kForce;
}
/// "force" / "velocity"; the unit: "N" / "m/s".
inline const char* to_string(CommandKind k) {
  return k == CommandKind::kVelocity ? "velocity" : "force";
}
inline const char* unit(CommandKind k) {
  return k == CommandKind::kVelocity ? "m/s" : "N";
}

/// What the last step did, for monitoring and tests.
struct StepInfo {
  bool ok = true;         ///< false: the optimiser failed and a fallback force was used
  int qp_iterations = 0;  ///< 0 for controllers without an optimiser
  int qp_status = 0;      ///< craned::qp::QpStatus as an integer (0 = solved)
  bool at_rest = false;   ///< the manoeuvre is complete (stopped / arrived)
};

/// The speed a braking keeps below, as a function of the time since its
/// decision: what a drive's safe-stop monitoring (SS1 / safe brake ramp,
/// IEC 61800-5-2) or an external safety relay can check, published with the
/// braking decision.
///   limit(t) = hold_speed_mps                                 t <= hold_s
///            = linear from hold_speed_mps to standstill_mps     hold_s < t < stop_s
///            = standstill_mps                                 t >= stop_s
struct SpeedRamp {
  bool valid = false;  ///< false: this controller publishes no ramp
  double hold_speed_mps = 0.0;
  double hold_s = 0.0;
  double stop_s = 0.0;
  double standstill_mps = 0.0;  ///< the monitor's standstill tolerance
  /// RT: the limit at `t_s` seconds after the decision (+inf when !valid).
  double limit_mps(double t_s) const {
    if (!valid) return 1e300;
    if (t_s <= hold_s) return hold_speed_mps;
    if (t_s >= stop_s) return standstill_mps;
    return standstill_mps + (hold_speed_mps - standstill_mps) * (stop_s - t_s) / (stop_s - hold_s);
  }
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// "optimal", "paper", "ua", "mpc", ...
  virtual const char* name() const = 0;
  /// Begins a manoeuvre from `state` at time `t_s`. For a braking controller
  /// this is the braking decision (the paper's t0); for a nominal controller,
  /// the start of a move towards its target. Allocation-free.
  virtual void start(const State& state, double t_s) = 0;
  /// One control period: returns the command to hold over the next period,
  /// of the kind command_kind() says: the trolley force (N, never more than
  /// the force limit) or the drive's speed setpoint (m/s, never faster than
  /// max(v_max, the speed at start())). Allocation-free.
  virtual double step(const State& state, double t_s) = 0;
  /// The kind (and unit) of step()'s command; fixed at construction from the
  /// crane's drive mode. The caller sends it to the drive as such
  /// (TrolleyDrive::command_force or command_velocity).
  virtual CommandKind command_kind() const = 0;
  virtual StepInfo last_step() const { return {}; }
  /// A braking controller's monitored ramp, valid from start() on (BrakingMpc
  /// with speed_bound initial); by default none. Allocation-free.
  virtual SpeedRamp speed_ramp() const { return {}; }
};

/// A controller for normal motion towards a target position.
class NominalController : public Controller {
 public:
  virtual void set_target(double x_target_m) = 0;
  virtual double target() const = 0;
  /// The trolley's travel limits, m (lo < hi). Controllers that plan
  /// positions ("fast") keep every predicted position inside them; the
  /// others ignore them. Default: unlimited. Allocation-free.
  virtual void set_travel_limits(double /*x_min_m*/, double /*x_max_m*/) {}
};

}  // namespace craned
