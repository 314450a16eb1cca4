# crane-stops: the stop-performance monitor's history (issue 13).
add_executable(crane-stops main.cpp)
target_link_libraries(crane-stops PRIVATE craned_safety_offline craned_tool_cli craned_json)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-stops PRIVATE -Wno-null-dereference)
