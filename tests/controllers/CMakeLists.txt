# Controller tests: closed-loop predictions on the nonlinear plant, the
# configuration rules, and (outside sanitizer builds) allocation-free steps.
craned_unit_test(test_controllers
  SOURCES test_braking.cpp test_nominal.cpp test_config.cpp test_fast.cpp test_velocity_mode.cpp
  LIBS craned_controllers)
if(TARGET craned_alloc_counter)
  craned_unit_test(test_controllers_alloc
    SOURCES test_alloc.cpp
    LIBS craned_controllers craned_alloc_counter)
endif()
