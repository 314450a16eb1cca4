# Driver interfaces (include/) and the drivers themselves.
add_library(craned_driver_api INTERFACE)
target_include_directories(craned_driver_api INTERFACE include)
# Drivers parse their parameters with the strict reader; they need nothing of
# the plant (only the simulated drivers and the perception link craned_model).
target_link_libraries(craned_driver_api INTERFACE craned_config)

# Order matters: builtin checks which driver libraries exist, so it comes last.
craned_add_subdirectories(
  common      # craned_drivers_common: to_string, scanner pose, DriverRegistry (table + plugin loader)
  sim         # craned_drivers_sim: simulated world, encoder, lidar, drive
  perception  # craned_perception: the nearest obstacle in the payload's corridor, from a scan
  canopen     # craned_drivers_canopen: SocketCAN, CANopen master, CiA 402 / 406
  sick        # craned_drivers_sick: SICK CoLa A scanner
  replay      # craned_drivers_replay: a recording's samples again (type: replay)
  builtin)    # craned_drivers_builtin: register_builtin_drivers() fills the table
