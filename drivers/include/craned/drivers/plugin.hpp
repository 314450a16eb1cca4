// Out-of-tree drivers: a shared object loaded at start-up with
// dlopen(RTLD_NOW | RTLD_LOCAL) that exports these two C symbols:
//
//   extern "C" std::uint32_t craned_driver_abi_version();   // must equal kDriverAbiVersion
//   extern "C" craned::drivers::Driver* craned_driver_create(const char* kind);
//
// `kind` is "swing_sensor", "range_scanner" or "trolley_drive"; the factory
// returns a new driver of that kind (owned by the caller, deleted with
// `delete`) or nullptr when the plugin has none. Bump kDriverAbiVersion on
// any change to driver.hpp or types.hpp.
#pragma once

#include <cstdint>

#include "craned/drivers/driver.hpp"

namespace craned::drivers {

inline constexpr std::uint32_t kDriverAbiVersion = 1;

inline constexpr const char* kAbiVersionSymbol = "craned_driver_abi_version";
inline constexpr const char* kCreateSymbol = "craned_driver_create";

using AbiVersionFn = std::uint32_t (*)();
using CreateFn = Driver* (*)(const char* kind);

}  // namespace craned::drivers
