# craned_perception: the nearest obstacle in the corridor the payload sweeps,
# from one lidar scan.
add_library(craned_perception src/obstacle_detector.cpp)
target_include_directories(craned_perception PUBLIC include)
target_link_libraries(craned_perception PUBLIC craned_drivers_common craned_driver_api craned_model)
