# craned_records: the one definition of the control cycle's record (the field
# table every writer walks: the telemetry CSV, the DDS State sample, its
# JSON, and later the recording). Header-only, depends on nothing.
add_library(craned_records INTERFACE)
target_include_directories(craned_records INTERFACE include)
