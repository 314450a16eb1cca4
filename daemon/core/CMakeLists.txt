# craned_daemon_core: the daemon's configuration, the real-time loop and its
# primitives (clock, schedule, histogram, RT set-up, swing observer,
# staleness monitor), and the telemetry thread (CSV, summary).
add_library(craned_daemon_core
  src/clock.cpp
  src/latency_histogram.cpp
  src/rt_setup.cpp
  src/sample_monitor.cpp
  src/rope_length_monitor.cpp
  src/swing_observer.cpp
  src/delay_compensator.cpp
  src/state_estimator.cpp
  src/daemon_config.cpp
  src/daemon_system.cpp
  src/control_loop.cpp
  src/run_summary.cpp
  src/telemetry_sink.cpp
  src/stop_monitor_service.cpp)
target_include_directories(craned_daemon_core PUBLIC include)
target_link_libraries(craned_daemon_core
  PUBLIC craned_model craned_driver_api craned_drivers_common craned_drivers_sim
         craned_drivers_builtin craned_perception craned_controllers craned_safety
         craned_safety_offline
         craned_dds_records craned_dds craned_rt Threads::Threads
  PRIVATE craned_version)
