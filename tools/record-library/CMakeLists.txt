# record-library: (re)records the library of recordings in tests/data/recordings
# deterministically in simulated time (docs/replay.md, "The library of recordings").
add_executable(record-library main.cpp)
target_link_libraries(record-library PRIVATE craned_daemon_recording craned_tool_cli yaml-cpp)
target_compile_options(record-library PRIVATE -Wno-null-dereference)  # CLI11 at -O2 (GCC 12)
