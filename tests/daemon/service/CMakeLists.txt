# Service integration: the watchdog gate, the logging and notify helpers
# (unit), and `systemd-analyze verify` of the unit (fails, never skips, when
# systemd-analyze is missing).
craned_unit_test(test_service
  SOURCES watchdog_gate_test.cpp logging_test.cpp
  LIBS craned_service)

if(CRANED_UNIT_TESTS_ONLY)
  return()
endif()
# ExecStart must name an existing executable: the test puts the built craned
# there (or, while daemon/app has no craned target, crane-monitor).
if(TARGET craned)
  set(_exec_target craned)
else()
  set(_exec_target crane-monitor)
endif()
get_property(_installed_unit GLOBAL PROPERTY CRANED_INSTALLED_UNIT)
add_test(NAME systemd_unit_verify
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh
                 ${PROJECT_SOURCE_DIR}/systemd/craned.service
                 ${_installed_unit}
                 ${PROJECT_SOURCE_DIR}/systemd/craned.sysusers
                 $<TARGET_FILE:${_exec_target}>)
set_tests_properties(systemd_unit_verify PROPERTIES LABELS "integration")
