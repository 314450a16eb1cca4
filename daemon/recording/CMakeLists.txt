# craned_daemon_recording: the daemon's MCAP recording (every driver sample,
# drive command, DDS command, event and cycle; docs/replay.md): recording
# decorators around the drivers, the loop's LoopTap, the channels' schemas.
find_package(nlohmann_json 3 REQUIRED)
add_library(craned_daemon_recording src/daemon_recorder.cpp src/replay.cpp)
target_include_directories(craned_daemon_recording PUBLIC include)
target_link_libraries(craned_daemon_recording
  PUBLIC craned_daemon_core craned_mcap craned_drivers_replay
  PRIVATE craned_version craned_safety_offline craned_dds nlohmann_json::nlohmann_json yaml-cpp)
target_compile_definitions(craned_daemon_recording PRIVATE
  CRANED_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  CRANED_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
