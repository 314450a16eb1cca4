# crane-brake: one braking manoeuvre on the nonlinear plant, printed as JSON.
add_executable(crane-brake main.cpp)
target_link_libraries(crane-brake PRIVATE craned_controllers craned_tool_cli craned_json)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-brake PRIVATE -Wno-null-dereference)
