// When the crane counts as at rest: the braking runs, the scenario runner,
// the supervisor's input and the daemon's shutdown all use this one test.
//
// Threads: any; at_rest() is pure arithmetic and runs in the real-time cycle.
#pragma once

#include "craned/model/crane_params.hpp"
#include "craned/model/state.hpp"

namespace craned::safety {

/// When the crane counts as stopped: |v| and the swing amplitude
/// sqrt(theta^2 + (l/g) theta_dot^2) both at or below these values.
struct RestCriterion {
  double velocity_mps = 0.002;
  double swing_rad = 0.001;
  bool at_rest(const CraneParams& p, const State& s) const;
  /// Once at rest, a braking run (run_braking) counts as moving again only
  /// beyond leave_factor times these bounds: a payload held within 1 mrad
  /// whose measured amplitude flickers about the bound is at rest.
  double leave_factor = 1.5;
  bool still_at_rest(const CraneParams& p, const State& s) const;
};

}  // namespace craned::safety
