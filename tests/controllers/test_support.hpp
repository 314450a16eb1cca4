// Shared helpers of the controller tests: the project's crane and controller
// configuration (config/crane.yaml), loaded once.
#pragma once

#include <memory>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/factory.hpp"
#include "craned/model/crane_params.hpp"

namespace craned::test {

inline std::string config_file() {
  return std::string(CRANED_SOURCE_DIR) + "/config/crane.yaml";
}

struct Setup {
  CraneParams crane;
  std::shared_ptr<const ControllersConfig> controllers;
};

inline const Setup& setup() {
  static const Setup s = [] {
    Setup out;
    auto root = config::MapReader::from_file(config_file());
    auto section = root.map("crane");
    out.crane = read_crane_params(section);
    out.controllers = read_controllers_config(root, out.crane);
    return out;
  }();
  return s;
}

}  // namespace craned::test
