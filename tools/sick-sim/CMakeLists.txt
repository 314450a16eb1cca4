# sick-sim: SICK LMS1xx simulator on 127.0.0.1 (CoLa A), for the sick_cola
# driver's integration tests and for running craned without a lidar. Its
# scanner and telegram encoder (craned_sicksim) scan craned's one world
# (craned_world), and are also linked by tests/world.
add_library(craned_sicksim STATIC sim_world.cpp replay.cpp)
target_include_directories(craned_sicksim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(craned_sicksim PUBLIC craned_world craned_drivers_sim craned_drivers_common
                                             craned_config craned_json craned_mcap)
add_executable(sick-sim main.cpp)
target_link_libraries(sick-sim PRIVATE craned_tool_cli craned_sicksim craned_drivers_sick craned_drivers_sim
                                       craned_config craned_json)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(sick-sim PRIVATE -Wno-null-dereference)
