// A driver plugin built against another ABI: the loader must refuse it
// before calling craned_driver_create.
#include <cstdint>
#include <cstdlib>

#include "craned/drivers/plugin.hpp"

extern "C" std::uint32_t craned_driver_abi_version() {
  return craned::drivers::kDriverAbiVersion + 998;
}

extern "C" craned::drivers::Driver* craned_driver_create(const char*) {
  std::abort();  // must never be called
}
