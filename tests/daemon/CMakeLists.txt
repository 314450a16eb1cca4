# Tests of the daemon: core (configuration, loop), dds, service.
craned_add_subdirectories(core dds service metrics)
