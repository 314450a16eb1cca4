# craned_drivers_sick: SICK LMS1xx / TiM5xx over CoLa A (ASCII, TCP 2111).
# The codec (cola.cpp) and the session logic (session.cpp) are pure and unit
# tested; cola_scanner.cpp is the driver with its I/O thread.
add_library(craned_drivers_sick
  src/cola.cpp
  src/session.cpp
  src/cola_scanner.cpp)
target_include_directories(craned_drivers_sick PUBLIC include)
target_link_libraries(craned_drivers_sick
  PUBLIC craned_driver_api
  PRIVATE craned_config spdlog::spdlog Threads::Threads)
