# crane-cmd: send one command (goto/stop/resume/estop/reset) and print the answer.
add_executable(crane-cmd main.cpp)
target_link_libraries(crane-cmd PRIVATE craned_tool_cli craned_dds)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-cmd PRIVATE -Wno-null-dereference)
