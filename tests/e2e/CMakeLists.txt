# End-to-end: craned on the hardware drivers (config/craned-hw.yaml) against
# crane-drive-sim on vcan0 and sick-sim on 127.0.0.1, inside a user-mode
# Linux kernel (tools/uml/run-uml-tests boots it once; test_uml_e2e.cpp runs
# the paper's scenario, one run per injected drive fault, craned with DDS
# seen by crane-monitor and stopped by crane-cmd, and craned stalled by
# SIGSTOP for 0.3 / 1.5 / 5 s while moving). The ctest fails
# when a test fails inside, when UML does not boot, or when no result comes
# back (run-uml-tests exits 90); it is never skipped.
if(NOT CRANED_UNIT_TESTS_ONLY)
  add_executable(e2e_uml_tests test_uml_e2e.cpp)
  target_link_libraries(e2e_uml_tests PRIVATE GTest::gtest)
  target_compile_definitions(e2e_uml_tests PRIVATE CRANED_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                                   CRANED_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The binaries the test starts (from ${PROJECT_BINARY_DIR}/bin).
  add_dependencies(e2e_uml_tests craned crane-drive-sim sick-sim crane-monitor crane-cmd)
  set(_uml_runner ${CMAKE_CURRENT_SOURCE_DIR}/../../tools/uml/run-uml-tests)
  add_test(NAME uml_e2e
           COMMAND ${_uml_runner} --work-dir ${CMAKE_CURRENT_BINARY_DIR}/uml --timeout 420
                   -- $<TARGET_FILE:e2e_uml_tests>)
  # Serial: UML is one process; a loaded host stalls the guest and the
  # drivers rightly trip on a stalled heartbeat.
  set_tests_properties(uml_e2e PROPERTIES LABELS integration TIMEOUT 450 RUN_SERIAL TRUE)
endif()
