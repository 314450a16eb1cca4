# craned itself: configuration, real-time loop, DDS, service integration,
# recording (MCAP).
craned_add_subdirectories(
  records  # craned_records: the cycle record's field table (header-only)
  core dds service record app)
