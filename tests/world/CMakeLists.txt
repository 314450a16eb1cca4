# The one world schema (craned_world) and its three users agreeing on one world.
craned_unit_test(test_world
  SOURCES world_layout_test.cpp
  LIBS craned_world)
