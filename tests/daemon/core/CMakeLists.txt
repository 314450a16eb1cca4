craned_unit_test(daemon_core_primitives_test
  SOURCES periodic_schedule_test.cpp latency_histogram_test.cpp clock_test.cpp
          rt_setup_test.cpp swing_observer_test.cpp sample_monitor_test.cpp
          delay_compensator_test.cpp state_estimator_test.cpp rope_length_monitor_test.cpp
  LIBS craned_daemon_core)

craned_unit_test(daemon_config_test
  SOURCES config_test.cpp
  LIBS craned_daemon_core)

craned_unit_test(daemon_control_loop_test
  SOURCES control_loop_test.cpp perception_loop_test.cpp homing_loop_test.cpp hoist_loop_test.cpp
  LIBS craned_daemon_core)

# The fail-safe loop (issue 9). This and daemon_control_loop_test write the
# rows of docs/safety.md's fault matrix when tools/fault-matrix runs them
# (fault_matrix.hpp); the ctest below checks the doc against them.
craned_unit_test(daemon_control_loop_fault_test
  SOURCES control_loop_fault_test.cpp
  LIBS craned_daemon_core)
# A check of the doc, not of the code: the sanitizer build runs the same tests
# one by one, and the three binaries in one process outlast any sane timeout
# there, so it is registered in the plain build only.
find_program(CRANED_PYTHON3 python3)
if(CRANED_PYTHON3 AND TARGET daemon_control_loop_fault_test AND NOT CRANED_SANITIZE)
  add_test(NAME fault_matrix_matches_the_tests
           COMMAND ${CRANED_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/fault-matrix --check
                   --build-dir ${PROJECT_BINARY_DIR})
  set_tests_properties(fault_matrix_matches_the_tests PROPERTIES LABELS unit TIMEOUT 300)
endif()

# The cycle allocates nothing (the counter replaces the allocator, so not in
# sanitizer builds).
if(TARGET craned_alloc_counter)
  craned_unit_test(daemon_control_loop_alloc_test
    SOURCES control_loop_alloc_test.cpp
    LIBS craned_daemon_core craned_alloc_counter)
endif()

# The busy soak: one simulated hour, random obstacles and GOTOs both ways
# (not in the sanitizer pass: an hour of cycles).
craned_integration_test(daemon_soak_test
  SOURCES soak_test.cpp
  LIBS craned_daemon_core
  LABELS soak)
# The same hour on the shipped state model: its envelope is a fault input,
# normal operation must stay inside it (no outside_envelope fault).
if(TARGET daemon_soak_test)
  add_test(NAME daemon_soak_state_model_test COMMAND daemon_soak_test)
  set_tests_properties(daemon_soak_state_model_test PROPERTIES
    ENVIRONMENT CRANED_SOAK_MODEL=state LABELS "integration;soak" TIMEOUT 600)
endif()

# craned's loop in simulated time against crane-scenario on the paper's scenario.
craned_integration_test(daemon_sim_vs_scenario_test
  SOURCES sim_vs_scenario_test.cpp
  LIBS craned_daemon_core)

# The executable end to end (needs build/bin/craned).
if(TARGET craned)
  craned_integration_test(daemon_craned_cli_test
    SOURCES craned_cli_test.cpp
    LIBS craned_daemon_core craned_version)
  if(TARGET daemon_craned_cli_test)
    add_dependencies(daemon_craned_cli_test craned craned_test_plugin_fake_swing)
    # A swing sensor whose activation takes its time (activate_delay_s).
    target_compile_definitions(daemon_craned_cli_test PRIVATE
      CRANED_TEST_PLUGIN_FAKE_SWING="$<TARGET_FILE:craned_test_plugin_fake_swing>")
  endif()
endif()

# The stop-performance monitor through the loop, and the envelope fault (issue 13).
craned_unit_test(daemon_stop_monitor_test
  SOURCES stop_monitor_loop_test.cpp
  LIBS craned_daemon_core)
