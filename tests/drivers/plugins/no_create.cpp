// A driver plugin that lacks craned_driver_create.
#include <cstdint>

#include "craned/drivers/plugin.hpp"

extern "C" std::uint32_t craned_driver_abi_version() {
  return craned::drivers::kDriverAbiVersion;
}
