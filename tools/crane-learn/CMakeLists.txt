# crane-learn: learns the safe-distance models offline (paper section 4.1)
# and evaluates both predictors on held-out states.
add_executable(crane-learn main.cpp)
target_link_libraries(crane-learn PRIVATE craned_tool_cli craned_plot craned_safety_offline)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-learn PRIVATE -Wno-null-dereference)
