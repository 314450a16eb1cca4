# Tests of the recording library (craned_mcap): the MCAP writer/reader and
# recovery, the JSON writer and schemas, the recorder thread; and the check
# of craned's files by the reference TypeScript reader (@mcap/core).
find_package(nlohmann_json 3 REQUIRED)

craned_unit_test(record_mcap_test
  SOURCES mcap_test.cpp json_test.cpp recorder_test.cpp attachment_test.cpp
  LIBS craned_mcap nlohmann_json::nlohmann_json)

# push() allocates nothing (the allocation counter is left out of sanitizer builds).
if(TARGET craned_alloc_counter)
  craned_unit_test(record_alloc_test
    SOURCES alloc_test.cpp
    LIBS craned_mcap craned_alloc_counter)
endif()

# The independent reader: files written by craned's recorder, read by the
# reference TypeScript reader (@mcap/core from tools/mcap-check's lockfile,
# installed by tools/deps).
if(NOT CRANED_UNIT_TESTS_ONLY)
  add_executable(mcap_sample mcap_sample.cpp)
  target_link_libraries(mcap_sample PRIVATE craned_mcap)
  add_test(NAME record_mcap_npm_check
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/npm_check.sh $<TARGET_FILE:mcap_sample>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/npm_check)
  set_tests_properties(record_mcap_npm_check PROPERTIES LABELS integration TIMEOUT 120)
endif()
