# libFuzzer targets (clang, -DCRANED_FUZZ=ON); run by tools/fuzz.
# The CoLa A target is defined in tests/sick/CMakeLists.txt; the MCAP reader
# target in mcap_fuzz.cmake.
include(${CMAKE_CURRENT_SOURCE_DIR}/can_fuzz.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/mcap_fuzz.cmake)
