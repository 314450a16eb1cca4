# craned_drivers_builtin: fills a DriverRegistry with every driver built into
# craned. The CANopen and SICK drivers are included when their libraries are
# part of the build (drivers/CMakeLists.txt adds those folders before this one).
add_library(craned_drivers_builtin src/builtin.cpp)
target_include_directories(craned_drivers_builtin PUBLIC include)
target_link_libraries(craned_drivers_builtin PUBLIC craned_drivers_common craned_drivers_sim
  PRIVATE craned_drivers_replay)
if(TARGET craned_drivers_canopen)
  target_link_libraries(craned_drivers_builtin PRIVATE craned_drivers_canopen)
  target_compile_definitions(craned_drivers_builtin PRIVATE CRANED_HAVE_CANOPEN=1)
endif()
if(TARGET craned_drivers_sick)
  target_link_libraries(craned_drivers_builtin PRIVATE craned_drivers_sick)
  target_compile_definitions(craned_drivers_builtin PRIVATE CRANED_HAVE_SICK=1)
endif()
