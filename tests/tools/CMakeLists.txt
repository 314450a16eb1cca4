# The command-line tools as other programs see them: exact JSON keys, and a
# message with a non-zero exit for bad arguments.
craned_integration_test(test_tools_cli
  SOURCES test_tools_cli.cpp test_craned_dds.cpp
  LIBS craned_model)
if(TARGET test_tools_cli)
  add_dependencies(test_tools_cli crane-brake crane-move crane-limit crane-bench crane-learn crane-scenario
                   craned crane-monitor crane-cmd)
endif()

# Every figures block of README.md and docs/*.md is one tools/figures makes,
# and every block it makes has its place (tools/figures --check; no build needed).
find_program(CRANED_PYTHON3 python3)
if(CRANED_PYTHON3)
  add_test(NAME figures_blocks_have_their_places
           COMMAND ${CRANED_PYTHON3} ${PROJECT_SOURCE_DIR}/tools/figures --check)
  set_tests_properties(figures_blocks_have_their_places PROPERTIES LABELS unit)
endif()
