# DDS: the command validator, settings, verdicts and journal (unit), the
# loopback round trip through DdsBridge and the tools, DDS Security with keys
# made at test time (integration). Every TEST that opens DDS uses its own
# domain id (71..89, 101..114), as ctest runs the TESTs of one executable in
# parallel processes; all of them on loopback only.
craned_unit_test(test_dds_unit
  SOURCES command_validator_test.cpp dds_settings_test.cpp state_fields_test.cpp journal_test.cpp
  LIBS craned_dds)

craned_integration_test(test_dds_loopback
  SOURCES loopback_test.cpp
  LIBS craned_dds)

craned_integration_test(test_dds_tools
  SOURCES tools_test.cpp
  LIBS craned_dds)
if(TARGET test_dds_tools)
  add_dependencies(test_dds_tools crane-monitor crane-cmd)
endif()

# The attacker of the security tests (its own process: one identity each).
if(NOT CRANED_UNIT_TESTS_ONLY)
  add_executable(dds-rogue dds_rogue.cpp)
  target_link_libraries(dds-rogue PRIVATE craned_dds)
endif()
craned_integration_test(test_dds_security
  SOURCES security_test.cpp
  LIBS craned_dds)
if(TARGET test_dds_security)
  add_dependencies(test_dds_security crane-monitor crane-cmd dds-rogue)
endif()

# craned itself: one crane id one daemon, DDS Security from craned.yaml, the
# journal without DDS (domains 113, 114).
craned_integration_test(test_craned_process
  SOURCES craned_process_test.cpp
  LIBS craned_dds)
if(TARGET test_craned_process)
  add_dependencies(test_craned_process craned crane-monitor crane-cmd)
endif()

# The loop's verdicts allocate nothing (not in sanitizer builds: the counter
# replaces the allocator).
if(TARGET craned_alloc_counter)
  craned_unit_test(test_dds_verdict_alloc
    SOURCES verdict_alloc_test.cpp
    LIBS craned_dds craned_alloc_counter)
endif()

# RESET_STOP_MARGINS over DDS Security to craned with a widened stop history
# (issue 13; domain 175).
craned_integration_test(test_stop_margins_dds
  SOURCES stop_margins_dds_test.cpp
  LIBS craned_dds craned_safety_offline)
if(TARGET test_stop_margins_dds)
  add_dependencies(test_stop_margins_dds craned crane-monitor crane-cmd)
endif()
