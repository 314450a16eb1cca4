# crane-monitor: live view of craned/state and craned/event (text or JSON).
add_executable(crane-monitor main.cpp)
target_link_libraries(crane-monitor PRIVATE craned_dds)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(crane-monitor PRIVATE -Wno-null-dereference)
