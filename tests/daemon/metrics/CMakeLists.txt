# The Prometheus endpoint: the sink and the metrics thread without HTTP, the
# loop's side of the queue, the metrics: section (unit); craned scraped over
# HTTP on loopback (integration: sockets, under the integration lock).
craned_unit_test(daemon_metrics_test
  SOURCES metrics_sink_test.cpp metrics_loop_test.cpp metrics_config_test.cpp
  LIBS craned_metrics craned_daemon_core craned_version)
if(TARGET daemon_metrics_test)
  target_include_directories(daemon_metrics_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../core)
endif()

if(TARGET craned)
  craned_integration_test(daemon_metrics_endpoint_test
    SOURCES metrics_endpoint_test.cpp
    LIBS craned_daemon_core craned_version)
  if(TARGET daemon_metrics_endpoint_test)
    add_dependencies(daemon_metrics_endpoint_test craned)
    target_include_directories(daemon_metrics_endpoint_test PRIVATE
                               ${CMAKE_CURRENT_SOURCE_DIR}/../core)
  endif()
endif()
