# sick-sim: SICK LMS1xx simulator on 127.0.0.1 (CoLa A), for the sick_cola
# driver's integration tests and for running craned without a lidar.
add_executable(sick-sim main.cpp sim_world.cpp)
target_link_libraries(sick-sim PRIVATE craned_drivers_sick craned_drivers_sim craned_config craned_json)
# GCC 12 reports a false null dereference inside CLI11's string helpers at -O2.
target_compile_options(sick-sim PRIVATE -Wno-null-dereference)
