# craned_world: the ONE world and obstacle schema (walls, boxes, circles,
# motion, appearance) and its ray caster, used by the sim drivers' SimWorld,
# crane-scenario's ideal lidar and sick-sim.
add_library(craned_world src/world_layout.cpp)
target_include_directories(craned_world PUBLIC include)
target_link_libraries(craned_world PUBLIC craned_config)
