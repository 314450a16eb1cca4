# craned_safety: the real-time part of the safe-distance logic: the danger
# zone, the obstacle tracker, the braking supervisor, the predictors' online
# side (SafeDistanceModel, StatePredictor: data and predict()), the learned
# model's data, the settings' readers and SafetyCycle, the per-cycle step.
# No file I/O: the learning, the braking runs, the scenarios and the learned
# model's file live in craned_safety_offline (control/safety_offline).
add_library(craned_safety
  src/rest_criterion.cpp
  src/safe_distance_model.cpp
  src/state_predictor.cpp
  src/danger_zone.cpp
  src/obstacle_tracker.cpp
  src/supervisor.cpp
  src/safety_config.cpp
  src/safety_cycle.cpp
  src/lookahead.cpp)
target_include_directories(craned_safety PUBLIC include)
target_link_libraries(craned_safety PUBLIC craned_model craned_controllers)
