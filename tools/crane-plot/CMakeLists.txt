# crane-plot: the plot of a craned CSV log (tools/demo), with the tools' one
# plotting module (craned_plot).
add_executable(crane-plot main.cpp)
target_link_libraries(crane-plot PRIVATE craned_tool_cli craned_plot)
target_compile_options(crane-plot PRIVATE -Wno-null-dereference)  # CLI11 at -O2 (GCC 12)
