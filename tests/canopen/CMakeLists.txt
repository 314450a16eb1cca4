# CANopen: codecs and state machines on the virtual bus (unit), and the real
# SocketCAN tests that run inside a user-mode Linux kernel (integration).
craned_unit_test(canopen_unit_tests
  SOURCES test_frames.cpp test_nmt.cpp test_sdo.cpp test_cia402.cpp test_cia406.cpp
          test_cia402_drive.cpp test_cia402_homing.cpp test_cia406_encoder.cpp test_config.cpp test_can_log.cpp
  LIBS craned_canopen_sim)
target_include_directories(canopen_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Not with CRANED_FUZZ either: the fuzz build links the sanitizer runtimes into these libraries.
if(TARGET craned_alloc_counter AND NOT CRANED_FUZZ)
  craned_unit_test(canopen_alloc_tests SOURCES test_alloc.cpp LIBS craned_canopen_sim craned_alloc_counter)
  target_include_directories(canopen_alloc_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# Real SocketCAN: canopen_uml_tests needs vcan0, so ctest runs it only inside
# a user-mode Linux kernel (tools/uml/run-uml-tests). The test fails when the
# tests fail, when UML does not boot, or when no result comes back.
if(NOT CRANED_UNIT_TESTS_ONLY)
  add_executable(canopen_uml_tests test_uml_socketcan.cpp)
  target_link_libraries(canopen_uml_tests PRIVATE craned_drivers_canopen GTest::gtest_main)
  target_compile_definitions(canopen_uml_tests PRIVATE CRANED_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(_uml_runner ${CMAKE_CURRENT_SOURCE_DIR}/../../tools/uml/run-uml-tests)
  add_test(NAME uml_can
           COMMAND ${_uml_runner} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/uml
                   --env CRANED_DRIVE_SIM=$<TARGET_FILE:crane-drive-sim>
                   -- $<TARGET_FILE:canopen_uml_tests>)
  # Serial: a loaded host stalls the guest (it is one process), and the drivers
  # rightly trip on a stalled heartbeat.
  set_tests_properties(uml_can PROPERTIES LABELS integration TIMEOUT 150 RUN_SERIAL TRUE)

  # Wire-level replay (issue 14): the encoder driver's candump -l log played
  # back with can-utils' canplayer gives the same samples.
  add_executable(canopen_uml_replay_tests test_uml_replay.cpp)
  target_link_libraries(canopen_uml_replay_tests PRIVATE craned_drivers_canopen GTest::gtest_main)
  target_compile_definitions(canopen_uml_replay_tests PRIVATE CRANED_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME uml_can_replay
           COMMAND ${_uml_runner} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/uml-replay
                   --env CRANED_DRIVE_SIM=$<TARGET_FILE:crane-drive-sim>
                   -- $<TARGET_FILE:canopen_uml_replay_tests>)
  set_tests_properties(uml_can_replay PROPERTIES LABELS integration TIMEOUT 150 RUN_SERIAL TRUE)
endif()
