# The command-line tools as other programs see them: exact JSON keys, and a
# message with a non-zero exit for bad arguments.
craned_integration_test(test_tools_cli
  SOURCES test_tools_cli.cpp test_craned_dds.cpp
  LIBS craned_model craned_safety_offline yaml-cpp)
if(TARGET test_tools_cli)
  add_dependencies(test_tools_cli crane-brake crane-move crane-limit crane-bench crane-learn crane-scenario
                   craned crane-monitor crane-cmd)
endif()
