# craned_safety: the safe-distance models (velocity polynomial and the
# state-aware grid), the danger zone, the obstacle filter, the braking
# supervisor, the per-cycle SafetyCycle and the closed-loop scenario runner.
add_library(craned_safety
  src/safe_distance_model.cpp
  src/braking_run.cpp
  src/learning.cpp
  src/state_predictor.cpp
  src/learned_model.cpp
  src/danger_zone.cpp
  src/obstacle_tracker.cpp
  src/supervisor.cpp
  src/safety_config.cpp
  src/safety_cycle.cpp
  src/scenario.cpp)
target_include_directories(craned_safety PUBLIC include)
target_link_libraries(craned_safety PUBLIC craned_model craned_controllers)
# SHA-256 of the learned model's content (learned_model.cpp), OpenSSL's EVP API.
find_package(OpenSSL REQUIRED)
target_link_libraries(craned_safety PRIVATE OpenSSL::Crypto Threads::Threads)
