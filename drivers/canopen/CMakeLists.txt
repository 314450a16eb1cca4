# craned_drivers_canopen: SocketCAN transport, a small CANopen master (NMT,
# SYNC, heartbeat, SDO, PDO, EMCY), the CiA 402 trolley drive and the CiA 406
# swing encoder. See include/craned/drivers/canopen/*.hpp.
add_library(craned_drivers_canopen
  src/bus_factory.cpp
  src/can_log.cpp
  src/cia402.cpp
  src/cia402_drive.cpp
  src/cia406.cpp
  src/cia406_encoder.cpp
  src/emcy.cpp
  src/error_frame.cpp
  src/nmt.cpp
  src/sdo.cpp
  src/socketcan.cpp
  src/virtual_bus.cpp)
target_include_directories(craned_drivers_canopen PUBLIC include)
target_link_libraries(craned_drivers_canopen PUBLIC craned_driver_api craned_config craned_rt Threads::Threads)

# craned_canopen_sim: simulated CiA 402 drive and CiA 406 encoder (object
# dictionary, SDO server, PDOs, heartbeat, EMCY, fault injection). Used by
# tools/crane-drive-sim and by the unit tests over the virtual bus.
add_library(craned_canopen_sim
  sim/src/object_dictionary.cpp
  sim/src/sim_drive.cpp
  sim/src/sim_encoder.cpp)
target_include_directories(craned_canopen_sim PUBLIC sim/include)
target_link_libraries(craned_canopen_sim PUBLIC craned_drivers_canopen)
