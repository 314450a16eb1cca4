craned_unit_test(test_model
  SOURCES test_crane_params.cpp test_plant.cpp test_linear_model.cpp test_drive.cpp test_hoist.cpp
  LIBS craned_model)
