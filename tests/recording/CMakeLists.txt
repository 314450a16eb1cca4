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

# The library of recordings (tests/data/recordings/*.mcap, made by
# tools/record-library; docs/replay.md): one ctest per file, found at
# configure time (CONFIGURE_DEPENDS: a file added later is picked up by the
# next build). With crane-replay (the Release build) the test runs it;
# in the sanitizer build (no tools) the same rerun through recording::replay
# in recording_library_test, with the stated tolerance (below).
add_executable(recording_library_test library_test.cpp)
target_link_libraries(recording_library_test PRIVATE craned_daemon_recording
                      nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(recording_library_test PRIVATE CRANED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_test(NAME recording_library_size
         COMMAND recording_library_test --gtest_filter=RecordingLibrary.EveryRecording*)
set_tests_properties(recording_library_size PROPERTIES LABELS unit)
file(GLOB library_recordings CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/data/recordings/*.mcap)
foreach(recording ${library_recordings})
  get_filename_component(name ${recording} NAME_WE)
  if(TARGET crane-replay AND NOT CRANED_UNIT_TESTS_ONLY)
    add_test(NAME recording_library_${name}
             COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/library_replay.py
                     $<TARGET_FILE:crane-replay> ${recording})
  else()
    add_test(NAME recording_library_${name}
             COMMAND recording_library_test --gtest_filter=RecordingLibrary.Replays*)
    # The recordings are made by the Release build (-O2); bit-exactness at
    # the sanitizer build's -O1 is not established, so there the stated
    # tolerance applies: the same decisions, every force within 0.01 N.
    set_tests_properties(recording_library_${name} PROPERTIES ENVIRONMENT
                         "CRANED_RECORDING=${recording};CRANED_FORCE_TOLERANCE_N=0.01")
  endif()
  set_tests_properties(recording_library_${name} PROPERTIES LABELS "unit;recording_library"
                       TIMEOUT 120)
endforeach()

# The reference reader (@mcap/core) on every recording of the library.
if(TARGET mcap_sample AND NOT CRANED_UNIT_TESTS_ONLY)
  add_test(NAME recording_library_npm_check
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/library_npm_check.sh $<TARGET_FILE:mcap_sample>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/library_npm_check)
  set_tests_properties(recording_library_npm_check PROPERTIES LABELS "integration;recording_library"
                       TIMEOUT 300)
endif()

# Recording twice with the same build gives the same decisions; a changed
# configuration makes the library's check fail and say how.
if(TARGET record-library AND TARGET crane-replay AND NOT CRANED_UNIT_TESTS_ONLY)
  add_test(NAME recording_library_reproducible
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/library_reproducible.sh
                   $<TARGET_FILE:record-library> $<TARGET_FILE:crane-replay>
                   $<TARGET_FILE:recording_library_test> ${PROJECT_SOURCE_DIR}
                   ${CMAKE_CURRENT_BINARY_DIR}/library_reproducible)
  set_tests_properties(recording_library_reproducible PROPERTIES LABELS "unit;recording_library"
                       TIMEOUT 300)
endif()
