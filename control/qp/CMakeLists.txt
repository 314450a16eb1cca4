# craned_qp: the dense dual active-set QP solver used by every MPC.
add_library(craned_qp
  src/gram_ldl.cpp
  src/qp_solver.cpp)
target_include_directories(craned_qp PUBLIC include)
target_link_libraries(craned_qp PUBLIC Eigen3::Eigen)
