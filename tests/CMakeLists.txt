# Tests. Unit tests carry the label "unit" (they run again under ASan/UBSan);
# integration tests carry "integration".
craned_add_subdirectories(support config json rt model qp controllers world safety drivers daemon record recording canopen sick e2e fuzz tools integration package)
