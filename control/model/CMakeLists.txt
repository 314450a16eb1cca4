add_library(craned_model
  src/config_reader.cpp
  src/crane_params.cpp
  src/plant.cpp
  src/linear_model.cpp)
target_include_directories(craned_model PUBLIC include)
target_link_libraries(craned_model PUBLIC Eigen3::Eigen yaml-cpp)
