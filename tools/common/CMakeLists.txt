# Header-only helpers shared by the tools.
add_library(craned_tool_cli INTERFACE)
target_include_directories(craned_tool_cli INTERFACE include)
