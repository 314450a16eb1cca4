// The one interface every trolley controller implements: configured once,
// then stepped by the caller once per control period with the measured state
// and the time. Time always comes from the caller, so tests step cycles
// without sleeping.
//
// Threads: construction and configuration at start-up; start() and step()
// run inside the real-time cycle and must not allocate, lock or log.
#pragma once

#include <cstdint>

#include "craned/model/state.hpp"

namespace craned {

/// What the last step did, for monitoring and tests.
struct StepInfo {
  bool ok = true;         ///< false: the optimiser failed and a fallback force was used
  int qp_iterations = 0;  ///< 0 for controllers without an optimiser
  int qp_status = 0;      ///< craned::qp::QpStatus as an integer (0 = solved)
  bool at_rest = false;   ///< the manoeuvre is complete (stopped / arrived)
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
  /// One control period: returns the trolley force (N) to hold over the next
  /// period. Allocation-free; never returns more than the force limit.
  virtual double step(const State& state, double t_s) = 0;
  virtual StepInfo last_step() const { return {}; }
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
