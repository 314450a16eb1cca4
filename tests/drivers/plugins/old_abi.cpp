// A driver plugin built for ABI version 1, the version before
// configure(const DriverParameters&) (its configure() took a
// config::MapReader&, a yaml-cpp node across the boundary). craned must
// refuse it, naming both versions and the path, before calling
// craned_driver_create: calling into an object with the old vtable would be
// undefined behaviour.
#include <cstdint>
#include <cstdlib>

#include "craned/drivers/plugin.hpp"

static_assert(craned::drivers::kDriverAbiVersion == 2,
              "this plugin stands for the version before the current one");

extern "C" std::uint32_t craned_driver_abi_version() {
  return 1;
}

extern "C" craned::drivers::Driver* craned_driver_create(const char*) {
  std::abort();  // must never be called
}
