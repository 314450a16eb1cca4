// Builds controllers by name from configuration. The controllers' settings
// live in sections of the YAML configuration next to `crane:`
// (config/crane.yaml; craned.yaml embeds the same sections):
//
//   braking_mpc:          BrakingMpc, ours ("optimal")
//   paper_braking_mpc:    PaperBrakingMpc, the paper's section 3 ("paper")
//   positioning_mpc:      PositioningMpc, section 5.1.1 ("mpc")
//   fast_positioning:     FastPositioningMpc, near-minimum-time positioning ("fast")
//   uniform_acceleration: UniformAcceleration ("ua", nominal and braking)
//
// Threads: start-up only.
#pragma once

#include <memory>
#include <string>

#include "craned/config/config_reader.hpp"
#include "craned/controllers/controller.hpp"
#include "craned/controllers/controllers_config.hpp"
#include "craned/model/crane_params.hpp"

namespace craned {

/// All controller settings, parsed and validated (strict) once; defined in
/// controllers_config.hpp.
struct ControllersConfig;

/// Reads the five sections from the root mapping of a configuration
/// (each section required; unknown keys are errors).
std::shared_ptr<const ControllersConfig> read_controllers_config(config::MapReader& root,
                                                                 const CraneParams& crane);

/// kind: "optimal" | "paper" | "ua". Throws std::invalid_argument for another.
std::unique_ptr<Controller> make_braking_controller(const std::string& kind,
                                                    const CraneParams& crane,
                                                    const ControllersConfig& config);
/// kind: "fast" | "mpc" | "ua". Throws std::invalid_argument for another.
std::unique_ptr<NominalController> make_nominal_controller(const std::string& kind,
                                                           const CraneParams& crane,
                                                           const ControllersConfig& config);

/// A stable text identifying a controller's settings (for learned-model files).
std::string fingerprint(const std::string& kind, const ControllersConfig& config);

}  // namespace craned
