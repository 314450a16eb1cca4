// Out-of-tree drivers: a shared object loaded at start-up with
// dlopen(RTLD_NOW | RTLD_LOCAL) that exports these two C symbols:
//
//   extern "C" std::uint32_t craned_driver_abi_version();   // must equal kDriverAbiVersion
//   extern "C" craned::drivers::Driver* craned_driver_create(const char* kind);
//
// `kind` is "swing_sensor", "range_scanner" or "trolley_drive"; the factory
// returns a new driver of that kind (owned by the caller, deleted with
// `delete`) or nullptr when the plugin has none. Bump kDriverAbiVersion on
// any change to driver.hpp, types.hpp or parameters.hpp: those three headers
// are everything that crosses the boundary (standard library types and the
// plain structs they define; a plugin parses its parameters with its own
// copy of the strict reader, parameter_reader.hpp).
//
// Versions: 1: configure(config::MapReader&) (a yaml-cpp node crossed the
// boundary); 2: configure(const DriverParameters&).
#pragma once

#include <cstdint>

#include "craned/drivers/driver.hpp"

namespace craned::drivers {

inline constexpr std::uint32_t kDriverAbiVersion = 2;

inline constexpr const char* kAbiVersionSymbol = "craned_driver_abi_version";
inline constexpr const char* kCreateSymbol = "craned_driver_create";

using AbiVersionFn = std::uint32_t (*)();
using CreateFn = Driver* (*)(const char* kind);

}  // namespace craned::drivers
