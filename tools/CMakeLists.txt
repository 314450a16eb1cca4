# Command-line tools (crane-brake, crane-bench, crane-learn, ...) and simulators.
if(CRANED_UNIT_TESTS_ONLY)
  return()
endif()
craned_add_subdirectories(common crane-brake crane-move crane-bench crane-learn crane-scenario crane-limit crane-stops
                          crane-monitor crane-cmd crane-drive-sim sick-sim crane-plot crane-replay)
