# crane-monitor: live view of craned/state and craned/event (ncurses on a
# terminal, text lines or JSON otherwise). The view's layout is a library of
# its own (craned_monitor_view) for tests/tools.
find_package(Curses REQUIRED)  # Debian's libncurses-dev
add_library(craned_monitor_view view.cpp)
target_include_directories(craned_monitor_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(craned_monitor_view PUBLIC craned_dds PRIVATE craned_daemon_core)

add_executable(crane-monitor main.cpp)
target_include_directories(crane-monitor PRIVATE ${CURSES_INCLUDE_DIRS})
target_link_libraries(crane-monitor PRIVATE craned_tool_cli craned_monitor_view craned_dds
                                            ${CURSES_LIBRARIES})
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-monitor PRIVATE -Wno-null-dereference)
