# craned_safety_offline: everything of the safe-distance logic that is not
# the real-time cycle (headers craned/safety/offline/): the braking runs and
# the learning on the nonlinear plant (paper Fig. 3a), fitting the models,
# the closed-loop scenario runner, and the learned model's file
# (learned_model_io.hpp: read, write, and load_safety_cycle()). Used by the
# tools and tests, and by the daemon at start-up (the model file) and in its
# telemetry thread (the run summary).
add_library(craned_safety_offline
  src/braking_run.cpp
  src/model_fitting.cpp
  src/learning.cpp
  src/learned_model_io.cpp
  src/scenario.cpp
  src/stop_monitor.cpp)
target_include_directories(craned_safety_offline PUBLIC include)
target_link_libraries(craned_safety_offline PUBLIC craned_safety craned_config craned_model
                                                   craned_controllers craned_world craned_json)
# SHA-256 of the learned model's content (learned_model_io.cpp), OpenSSL's
# EVP API; the learning runs its braking runs in threads (model_fitting.cpp).
find_package(OpenSSL REQUIRED)
target_link_libraries(craned_safety_offline PRIVATE OpenSSL::Crypto Threads::Threads)
