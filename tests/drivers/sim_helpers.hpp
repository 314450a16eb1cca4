// Helpers shared by the driver tests: the paper's crane, and drivers built
// from YAML text through the same strict readers the daemon uses.
#pragma once

#include <memory>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/drivers/parameters.hpp"
#include "craned/drivers/sim/world.hpp"
#include "craned/model/crane_params.hpp"

namespace craned::drivers::test {

/// The paper's crane: M = 20 kg, m = 5 kg, l = 1.6 m, g = 9.8 (CraneParams defaults).
inline CraneParams paper_crane() {
  return CraneParams{};
}

inline config::MapReader yaml(const std::string& text) {
  return config::MapReader::from_string(text, "test.yaml");
}

/// A SimWorld from the text of its `world:` mapping ("{}" for the defaults).
inline std::shared_ptr<sim::SimWorld> make_world(const std::string& world_yaml,
                                                 const CraneParams& crane = paper_crane()) {
  auto r = yaml(world_yaml);
  return std::make_shared<sim::SimWorld>(crane, r);
}

/// Driver parameters from the text of their mapping (what configure() gets).
inline DriverParameters parameters(const std::string& text) {
  return DriverParameters::from_text(text, "test.yaml");
}

/// Configures `driver` from the text of its mapping.
template <typename D>
void configure(D& driver, const std::string& text) {
  driver.configure(parameters(text));
}

inline constexpr TimeNs kMs = 1'000'000;

}  // namespace craned::drivers::test
