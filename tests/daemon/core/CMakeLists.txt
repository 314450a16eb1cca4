craned_unit_test(daemon_core_primitives_test
  SOURCES periodic_schedule_test.cpp latency_histogram_test.cpp clock_test.cpp
          rt_setup_test.cpp swing_observer_test.cpp sample_monitor_test.cpp
          delay_compensator_test.cpp state_estimator_test.cpp
  LIBS craned_daemon_core)

craned_unit_test(daemon_config_test
  SOURCES config_test.cpp
  LIBS craned_daemon_core)

craned_unit_test(daemon_control_loop_test
  SOURCES control_loop_test.cpp
  LIBS craned_daemon_core)

# The fail-safe loop (issue 9). This and daemon_control_loop_test write the
# rows of docs/safety.md's fault matrix when tools/fault-matrix runs them
# (fault_matrix.hpp); the ctest below checks the doc against them.
craned_unit_test(daemon_control_loop_fault_test
  SOURCES control_loop_fault_test.cpp
  LIBS craned_daemon_core)
find_program(CRANED_PYTHON3 python3)
if(CRANED_PYTHON3 AND TARGET daemon_control_loop_fault_test)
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

# craned's loop in simulated time against crane-scenario on the paper's scenario.
craned_integration_test(daemon_sim_vs_scenario_test
  SOURCES sim_vs_scenario_test.cpp
  LIBS craned_daemon_core)

# The executable end to end (needs build/bin/craned).
if(TARGET craned)
  craned_integration_test(daemon_craned_cli_test
    SOURCES craned_cli_test.cpp
    LIBS craned_daemon_core)
  if(TARGET daemon_craned_cli_test)
    add_dependencies(daemon_craned_cli_test craned craned_test_plugin_fake_swing)
    # A swing sensor whose activation takes its time (activate_delay_s).
    target_compile_definitions(daemon_craned_cli_test PRIVATE
      CRANED_TEST_PLUGIN_FAKE_SWING="$<TARGET_FILE:craned_test_plugin_fake_swing>")
  endif()
endif()
