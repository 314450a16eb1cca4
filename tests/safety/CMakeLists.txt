# Tests of craned_safety and craned_safety_offline. Unit tests run again under ASan/UBSan.
craned_unit_test(safety_unit_test
  SOURCES safe_distance_model_test.cpp learned_model_test.cpp danger_zone_test.cpp
          obstacle_tracker_test.cpp supervisor_test.cpp safety_config_test.cpp
          safety_cycle_test.cpp state_predictor_test.cpp
  LIBS craned_safety craned_safety_offline)

# SafetyCycle::step allocates nothing (the allocation counter replaces the
# allocator, so not in sanitizer builds).
if(TARGET craned_alloc_counter)
  craned_unit_test(safety_cycle_alloc_test
    SOURCES safety_cycle_alloc_test.cpp
    LIBS craned_safety craned_safety_offline craned_alloc_counter)
endif()

# The stop history on disk: durable writes, leftovers, write failures.
craned_unit_test(safety_stop_history_test
  SOURCES stop_history_file_test.cpp
  LIBS craned_safety_offline)

# Closed loop on the nonlinear plant with the committed learned models.
craned_integration_test(safety_scenario_test
  SOURCES scenario_test.cpp scenario_fast_test.cpp predictor_test.cpp model_integrity_test.cpp
          stop_monitor_test.cpp lookahead_test.cpp
  LIBS craned_safety craned_safety_offline)
