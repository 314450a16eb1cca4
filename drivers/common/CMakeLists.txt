# craned_drivers_common: to_string for the driver types, the scanner mounting
# pose, and the DriverRegistry (the explicit table of built-in drivers plus the
# dlopen loader for out-of-tree driver plugins).
add_library(craned_drivers_common
  src/to_string.cpp
  src/scanner_mount.cpp
  src/registry.cpp)
target_include_directories(craned_drivers_common PUBLIC include)
target_link_libraries(craned_drivers_common PUBLIC craned_driver_api craned_config PRIVATE ${CMAKE_DL_LIBS})
