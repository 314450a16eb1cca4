# craned itself: configuration, real-time loop, DDS, service integration,
# recording (MCAP), the Prometheus metrics endpoint.
craned_add_subdirectories(
  records  # craned_records: the cycle record's field table (header-only)
  core dds service record recording metrics app)
