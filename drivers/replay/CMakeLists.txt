# craned_drivers_replay: the recorded form of the driver samples (topics,
# schemas, JSON both ways) and the replay drivers (type: replay) that deliver
# a recording's samples again (docs/replay.md).
find_package(nlohmann_json 3 REQUIRED)
add_library(craned_drivers_replay
  src/recorded_samples.cpp
  src/replay_drivers.cpp)
target_include_directories(craned_drivers_replay PUBLIC include)
target_link_libraries(craned_drivers_replay
  PUBLIC craned_drivers_common craned_driver_api craned_mcap nlohmann_json::nlohmann_json)
