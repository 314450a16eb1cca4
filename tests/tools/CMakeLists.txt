# The command-line tools as other programs see them: exact JSON keys, and a
# message with a non-zero exit for bad arguments.
craned_integration_test(test_tools_cli
  SOURCES test_tools_cli.cpp test_craned_dds.cpp
  LIBS craned_model craned_safety_offline yaml-cpp)
if(TARGET test_tools_cli)
  add_dependencies(test_tools_cli crane-brake crane-move crane-limit crane-bench crane-learn crane-scenario crane-stops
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

# Every C++ source is formatted by .clang-format (clang-format 14, tools/deps
# installs it; tools/format-check --fix reformats).
find_program(CRANED_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(CRANED_CLANG_FORMAT)
  add_test(NAME clang_format
           COMMAND bash ${PROJECT_SOURCE_DIR}/tools/format-check ${CRANED_CLANG_FORMAT})
  set_tests_properties(clang_format PROPERTIES LABELS unit)
endif()

# crane-monitor's live view: the layout at several terminal sizes (unit), and
# the ncurses program under tmux against a running craned (integration: DDS
# domain 210, under the integration lock like every DDS test).
if(TARGET craned_monitor_view)
  craned_integration_test(test_monitor_view
    SOURCES monitor_view_test.cpp
    LIBS craned_monitor_view)
endif()
if(TARGET crane-monitor AND TARGET craned)
  add_test(NAME monitor_tmux
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/monitor_tmux_test.sh
                   $<TARGET_FILE:crane-monitor> $<TARGET_FILE:craned> ${PROJECT_SOURCE_DIR} 210)
  set_tests_properties(monitor_tmux PROPERTIES LABELS "integration" TIMEOUT 180)
endif()
if(TARGET craned_plot)
  craned_integration_test(test_plot
    SOURCES plot_test.cpp
    LIBS craned_plot)
endif()
