# craned itself: configuration, real-time loop, DDS, service integration,
# recording (MCAP).
craned_add_subdirectories(core dds service record app)
