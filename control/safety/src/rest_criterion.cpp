#include "craned/safety/rest_criterion.hpp"

#include <cmath>

namespace craned::safety {

bool RestCriterion::at_rest(const CraneParams& p, const State& s) const {
  return std::abs(s[kV]) <= velocity_mps &&
         p.swing_amplitude_rad(s[kTheta], s[kThetaDot]) <= swing_rad;
}

}  // namespace craned::safety
