# craned_model: crane parameters, the nonlinear plant and the linear model.
add_library(craned_model
  src/crane_params.cpp
  src/plant.cpp
  src/hoist.cpp
  src/linear_model.cpp)
target_include_directories(craned_model PUBLIC include)
target_link_libraries(craned_model PUBLIC craned_config Eigen3::Eigen)
