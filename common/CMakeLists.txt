# The lowest layer, used by every other: no physics, no threads.
craned_add_subdirectories(
  config   # craned_config: the strict YAML reader (config::MapReader)
  json     # craned_json: JSON through nlohmann-json (off the real-time path)
  rt)      # craned_rt: SpscQueue, History, fixed-size text (header-only)
