# crane-replay: a recording rerun through this build's loop, compared cycle
# by cycle (docs/replay.md).
add_executable(crane-replay main.cpp)
target_link_libraries(crane-replay PRIVATE craned_daemon_recording craned_tool_cli craned_plot)
target_compile_options(crane-replay PRIVATE -Wno-null-dereference)  # CLI11 at -O2 (GCC 12)
