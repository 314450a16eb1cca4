// The rope length input: the hoist's rope length as a driver (kind
// "rope_length_sensor"): an encoder on the hoist drum (CiA 406, counts x
// metres per count) or the hoist drive's position, or the simulated hoist
// (drivers/sim/hoist_encoder.hpp). Same lifecycle and threading as every
// driver (driver.hpp); read() is RT.
#pragma once

#include "craned/drivers/driver.hpp"
#include "craned/drivers/types.hpp"

namespace craned::drivers {

/// One reading of the rope length.
struct RopeLengthSample {
  SampleHeader header;
  double length_m = 0.0;  ///< rope from the trolley's sheave to the payload's centre, m
};

class RopeLengthSensor : public Driver {
 public:
  /// RT. The newest sample available at `now` (the same one again when
  /// nothing new arrived: its sequence tells).
  virtual RopeLengthSample read(TimeNs now) = 0;
};

}  // namespace craned::drivers
