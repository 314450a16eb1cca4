# crane-limit: the physical limit of braking (shortest payload reach), as JSON.
add_executable(crane-limit main.cpp)
target_link_libraries(crane-limit PRIVATE craned_controllers craned_tool_cli craned_json)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-limit PRIVATE -Wno-null-dereference)
