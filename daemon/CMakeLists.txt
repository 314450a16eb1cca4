# craned itself: configuration, real-time loop, DDS, service integration.
craned_add_subdirectories(core dds service app)
