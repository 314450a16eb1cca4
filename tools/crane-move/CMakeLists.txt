# crane-move: one positioning move on the nonlinear plant, printed as JSON.
add_executable(crane-move main.cpp)
target_link_libraries(crane-move PRIVATE craned_controllers craned_tool_cli)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-move PRIVATE -Wno-null-dereference)
