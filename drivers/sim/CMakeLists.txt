# craned_drivers_sim: one simulated world (the nonlinear plant, obstacles,
# walls) shared by the simulated encoder, lidar and trolley drive.
add_library(craned_drivers_sim
  src/world.cpp
  src/encoder.cpp
  src/lidar.cpp
  src/drive.cpp
  src/hoist_encoder.cpp)
target_include_directories(craned_drivers_sim PUBLIC include)
target_link_libraries(craned_drivers_sim PUBLIC craned_drivers_common craned_driver_api craned_model craned_world)
