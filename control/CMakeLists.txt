# The control core: physics, optimiser, controllers and the safe-distance logic,
# and below them the primitives every layer uses (config, json, rt).
# Pure computation: no sockets, no clocks; time is always passed in.
craned_add_subdirectories(
  version      # craned_version: project(VERSION) + git describe (--version, STARTED, summary)
  config       # craned_config: the strict YAML reader (config::MapReader)
  json         # craned_json: JSON through nlohmann-json (off the real-time path)
  rt           # craned_rt: SpscQueue, History, fixed-size text (header-only)
  model        # craned_model: parameters, plant, linear model
  qp           # craned_qp: dense active-set QP solver
  controllers  # craned_controllers: braking and nominal controllers
  world        # craned_world: the world and obstacle schema, its ray caster
  safety       # craned_safety: safe distance, obstacle filter, supervisor (real time)
  safety_offline)  # craned_safety_offline: learning, braking runs, scenarios, model files
