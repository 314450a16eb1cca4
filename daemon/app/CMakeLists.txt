# craned, the daemon executable (build/bin/craned).
if(CRANED_UNIT_TESTS_ONLY)
  return()
endif()
add_executable(craned src/main.cpp)
target_link_libraries(craned PRIVATE craned_daemon_core craned_daemon_recording craned_metrics craned_dds craned_service craned_tool_cli craned_version spdlog::spdlog)
install(TARGETS craned RUNTIME DESTINATION bin)
