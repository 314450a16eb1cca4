# craned_metrics: the Prometheus endpoint (Debian's prometheus-cpp: core for
# the registry, pull for the HTTP exposer). MetricsSink turns the loop's
# MetricsRecords, the events and the DDS counters into metrics (testable
# without a socket); MetricsService serves them and runs the metrics thread.
find_package(prometheus-cpp CONFIG REQUIRED)

add_library(craned_metrics
  src/metrics_sink.cpp
  src/metrics_service.cpp)
target_include_directories(craned_metrics PUBLIC include)
target_link_libraries(craned_metrics
  PUBLIC craned_daemon_core craned_dds prometheus-cpp::core Threads::Threads
  PRIVATE prometheus-cpp::pull craned_version)
