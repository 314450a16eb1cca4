# DDS: the command validator and settings (unit), the loopback round trip
# through DdsBridge and the tools (integration). Every TEST that opens DDS
# uses its own domain id (71..89), as ctest runs the TESTs of one executable
# in parallel processes; all of them on loopback only.
craned_unit_test(test_dds_unit
  SOURCES command_validator_test.cpp dds_settings_test.cpp state_fields_test.cpp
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
