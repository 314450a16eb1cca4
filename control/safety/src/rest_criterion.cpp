#include "craned/safety/rest_criterion.hpp"

#include <cmath>

namespace craned::safety {

bool RestCriterion::at_rest(const CraneParams& p, const State& s) const {
  return std::abs(s[kV]) <= velocity_mps &&
         p.swing_amplitude_rad(s[kTheta], s[kThetaDot]) <= swing_rad;
}

bool RestCriterion::still_at_rest(const CraneParams& p, const State& s) const {
  return std::abs(s[kV]) <= leave_factor * velocity_mps &&
         p.swing_amplitude_rad(s[kTheta], s[kThetaDot]) <= leave_factor * swing_rad;
}

}  // namespace craned::safety
