# Tests of the daemon's recording (daemon/recording), the replay drivers
# (drivers/replay) and crane-replay (docs/replay.md).
find_package(nlohmann_json 3 REQUIRED)

craned_unit_test(recording_test
  SOURCES recording_test.cpp
  LIBS craned_daemon_recording craned_drivers_replay nlohmann_json::nlohmann_json)

# craned --record end to end, and the reference reader on its file.
if(TARGET craned AND NOT CRANED_UNIT_TESTS_ONLY)
  craned_integration_test(recording_craned_test
    SOURCES craned_record_test.cpp
    LIBS craned_daemon_recording craned_drivers_replay craned_safety_offline
         nlohmann_json::nlohmann_json)
  add_dependencies(recording_craned_test craned)
  add_test(NAME recording_npm_check
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/npm_check.sh $<TARGET_FILE:craned>
                   $<TARGET_FILE:mcap_sample> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/npm_check)
  set_tests_properties(recording_npm_check PROPERTIES LABELS integration TIMEOUT 180)
endif()

# The replay drivers and the rerun library behind crane-replay.
craned_unit_test(replay_test
  SOURCES replay_test.cpp
  LIBS craned_daemon_recording craned_drivers_replay nlohmann_json::nlohmann_json)

# crane-replay end to end on a recording of the paper's scenario.
if(TARGET craned AND TARGET crane-replay AND NOT CRANED_UNIT_TESTS_ONLY)
  add_test(NAME crane_replay_paper
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/crane_replay.sh $<TARGET_FILE:craned>
                   $<TARGET_FILE:crane-replay> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/crane_replay)
  set_tests_properties(crane_replay_paper PROPERTIES LABELS integration TIMEOUT 300)
endif()
