# Helpers shared by the tools: the CLI helpers (header-only: --version, exit
# codes in --help, usage errors) and the one plotting module (gnuplot).
add_library(craned_tool_cli INTERFACE)
target_include_directories(craned_tool_cli INTERFACE include)
target_link_libraries(craned_tool_cli INTERFACE craned_version)

add_library(craned_plot src/plot.cpp)
target_include_directories(craned_plot PUBLIC include)
