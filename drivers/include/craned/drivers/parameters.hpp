// A driver's parameters as they cross the plugin boundary: plain standard
// types only, so that the boundary is covered by kDriverAbiVersion
// (plugin.hpp) and no type of another library (yaml-cpp's nodes, the strict
// reader's state) is shared between craned and a plugin that may have been
// built against another version of it.
//
// The parameters are the YAML text they were written in, with where they are
// in it: the driver parses that text with its own strict reader
// (read_parameters(), parameter_reader.hpp, compiled into the driver), so
// its errors still name the file, the line, the key path and the value.
//
// Part of the driver ABI: bump kDriverAbiVersion on any change here.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace craned::drivers {

struct DriverParameters {
  /// The YAML document that holds the mapping: the configuration file's text.
  /// Empty: the driver has no parameters (the mapping is empty).
  std::string document;
  /// The keys from the document's root down to the mapping, e.g.
  /// {"drivers", "swing_sensor", "parameters"}; empty: the root itself.
  std::vector<std::string> keys;
  /// The file's name, for messages ("config/craned.yaml").
  std::string source;

  /// "drivers.swing_sensor.parameters" (the keys joined with '.').
  std::string key_path() const {
    std::string path;
    for (const std::string& k : keys) path += (path.empty() ? "" : ".") + k;
    return path;
  }

  /// Parameters whose document is the mapping itself (tests, tools).
  static DriverParameters from_text(std::string yaml, std::string source_name = "parameters") {
    DriverParameters p;
    p.document = std::move(yaml);
    p.source = std::move(source_name);
    return p;
  }
};

}  // namespace craned::drivers
