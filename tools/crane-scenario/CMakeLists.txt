# crane-scenario: a closed-loop scenario in simulated time (SafetyCycle on the
# nonlinear plant), summary JSON, CSV trace and plot.
add_executable(crane-scenario main.cpp)
target_link_libraries(crane-scenario PRIVATE craned_tool_cli craned_plot craned_safety_offline)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-scenario PRIVATE -Wno-null-dereference)
