// The driver's side of DriverParameters (parameters.hpp): the strict reader
// (config::MapReader, craned_config) over the mapping. Header-only and
// compiled into each driver and plugin, so every driver parses its own
// parameters with its own yaml-cpp: nothing of the reader crosses the
// plugin boundary.
//
//   void MyDriver::configure(const DriverParameters& p) {
//     config::MapReader params = read_parameters(p);
//     gain_ = params.number("gain", config::Range::positive());
//     params.finish();  // unknown keys are errors
//   }
//
// Threads: configure() only (start-up; parses, allocates, throws
// config::ConfigError naming file:line:key and the value).
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/parameters.hpp"

namespace craned::drivers {

inline config::MapReader read_parameters(const DriverParameters& p) {
  if (p.document.empty()) {
    return config::MapReader(YAML::Node(YAML::NodeType::Map), p.source, p.key_path());
  }
  config::MapReader r = config::MapReader::from_string(p.document, p.source);
  for (const std::string& key : p.keys) {
    // "name[i]": entry i of the sequence `name` (drivers.range_scanners[1]).
    const std::size_t open = key.find('[');
    if (open != std::string::npos && key.back() == ']') {
      const std::size_t index = std::stoul(key.substr(open + 1, key.size() - open - 2));
      std::vector<config::MapReader> entries = r.maps(key.substr(0, open));
      r = entries.at(index);
    } else {
      r = r.map(key);
    }
  }
  return r;
}

}  // namespace craned::drivers
