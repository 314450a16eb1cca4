# crane-bench: `--reference` runs the reference QP closed loop and prints one
# JSON object; otherwise Google Benchmark runs (arguments forwarded).
find_package(benchmark REQUIRED)
add_executable(crane-bench main.cpp reference_loop.cpp bench_qp.cpp)
target_link_libraries(crane-bench PRIVATE craned_tool_cli craned_qp craned_model craned_json benchmark::benchmark)
# The controllers' benchmarks, once they exist.
if(TARGET craned_controllers AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_controllers.cpp)
  target_sources(crane-bench PRIVATE bench_controllers.cpp bench_hoist.cpp)
  target_link_libraries(crane-bench PRIVATE craned_controllers)
endif()
# The delay compensation of the control cycle.
if(TARGET craned_daemon_core)
  target_sources(crane-bench PRIVATE bench_delay.cpp)
  target_link_libraries(crane-bench PRIVATE craned_daemon_core)
endif()
# The state predictor's predict() and the learned model's start-up checks.
if(TARGET craned_safety_offline)
  target_sources(crane-bench PRIVATE bench_predictor.cpp)
  target_link_libraries(crane-bench PRIVATE craned_safety_offline)
  target_compile_definitions(crane-bench PRIVATE CRANED_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# What recording costs the cycle (the recorder's push).
if(TARGET craned_mcap)
  target_sources(crane-bench PRIVATE bench_recorder.cpp)
  target_link_libraries(crane-bench PRIVATE craned_mcap)
endif()
