# craned_controllers: the braking and nominal controllers (controller.hpp),
# their configuration and factory, and the offline braking simulation.
add_library(craned_controllers
  src/factory.cpp
  src/crane_file.cpp
  src/uniform_acceleration.cpp
  src/paper_braking_mpc.cpp
  src/braking_mpc.cpp
  src/positioning_mpc.cpp
  src/fast_positioning_mpc.cpp
  src/braking_sim.cpp
  src/move_sim.cpp
  src/braking_limit.cpp
  src/move_limit.cpp)
target_include_directories(craned_controllers PUBLIC include)
target_link_libraries(craned_controllers PUBLIC craned_model craned_qp)
