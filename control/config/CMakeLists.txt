# craned_config: strict reading of YAML configuration (config::MapReader,
# config::ConfigError with file:line:key). Start-up only; links yaml-cpp and
# nothing of the plant, so that drivers and plugins can parse their
# parameters without pulling in Eigen or the model.
add_library(craned_config src/config_reader.cpp)
target_include_directories(craned_config PUBLIC include)
target_link_libraries(craned_config PUBLIC yaml-cpp)
