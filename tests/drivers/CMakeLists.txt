# Tests of the driver infrastructure, the simulated drivers and the perception.

# Plugins for the registry tests, kept out of build/lib (they are not drivers
# anyone should load): one good plugin, one with another ABI version, one
# built for the previous ABI version (1), one without craned_driver_create.
foreach(plugin fake_swing bad_abi old_abi no_create)
  add_library(craned_test_plugin_${plugin} MODULE plugins/${plugin}.cpp)
  target_link_libraries(craned_test_plugin_${plugin} PRIVATE craned_driver_api)
  set_target_properties(craned_test_plugin_${plugin} PROPERTIES
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/plugins)
endforeach()

craned_unit_test(test_drivers
  SOURCES registry_test.cpp sim_world_test.cpp sim_hoist_test.cpp sim_encoder_test.cpp sim_lidar_test.cpp
          sim_drive_test.cpp perception_test.cpp
  LIBS craned_drivers_builtin craned_drivers_sim craned_drivers_common craned_perception)
target_compile_definitions(test_drivers PRIVATE
  CRANED_TEST_PLUGIN_FAKE_SWING="$<TARGET_FILE:craned_test_plugin_fake_swing>"
  CRANED_TEST_PLUGIN_BAD_ABI="$<TARGET_FILE:craned_test_plugin_bad_abi>"
  CRANED_TEST_PLUGIN_OLD_ABI="$<TARGET_FILE:craned_test_plugin_old_abi>"
  CRANED_TEST_PLUGIN_NO_CREATE="$<TARGET_FILE:craned_test_plugin_no_create>")
target_link_libraries(test_drivers PRIVATE ${CMAKE_DL_LIBS})
add_dependencies(test_drivers craned_test_plugin_fake_swing craned_test_plugin_bad_abi
                 craned_test_plugin_old_abi
                 craned_test_plugin_no_create)

# The real-time calls allocate nothing (needs the allocation counter, which is
# left out of sanitizer builds).
if(TARGET craned_alloc_counter)
  craned_unit_test(test_drivers_rt
    SOURCES rt_allocation_test.cpp
    LIBS craned_drivers_sim craned_perception craned_alloc_counter)
endif()
