// The installed template's placeholders (/etc/craned/craned.yaml and
// crane.yaml of the Debian package, config/template/): every value the
// integrator must measure or choose reads FILL-IN, and reading such a file
// fails naming each one. MapReader::from_file / from_string call
// require_filled_in on every document, so craned, the tools and the crane
// file all refuse the unfilled template. Start-up only (not real time).
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>

namespace craned::config {

/// A placeholder: any string scalar starting with this text, e.g.
/// `rope_length_m: FILL-IN` or `interface: "FILL-IN the drive's CAN interface"`.
inline constexpr const char* kTemplateMarker = "FILL-IN";

/// Throws ConfigError (craned/config/config_reader.hpp) when `root`, read
/// from `source`, holds a placeholder anywhere (nested mappings and
/// sequences included). The message says the file is the unfilled template
/// (docs/commissioning.md) and lists each one as
/// "source:LINE: key.path: not filled in (VALUE)"; key_path() and line()
/// are the first one's.
void require_filled_in(const YAML::Node& root, const std::string& source);

}  // namespace craned::config
