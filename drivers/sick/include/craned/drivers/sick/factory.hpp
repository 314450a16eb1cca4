// Factory of the SICK CoLa A range scanner (LMS1xx / TiM5xx over TCP), for
// the built-in driver table. Called on the start-up thread.
#pragma once

#include <memory>

#include "craned/drivers/driver.hpp"

namespace craned::drivers::sick {

std::unique_ptr<craned::drivers::RangeScanner> make_sick_cola_scanner();

}  // namespace craned::drivers::sick
