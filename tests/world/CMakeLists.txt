# The one world schema (craned_world) and its three users agreeing on one world.
craned_unit_test(test_world
  SOURCES world_layout_test.cpp
  LIBS craned_world)

# One world file read by SimWorld, the scenario and sick-sim (pure: no sockets).
if(TARGET craned_sicksim)
  craned_unit_test(test_world_agreement
    SOURCES world_agreement_test.cpp
    LIBS craned_world craned_drivers_sim craned_safety_offline craned_sicksim craned_drivers_sick)
endif()
