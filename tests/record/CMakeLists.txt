# Tests of the recording library (craned_mcap): the MCAP writer/reader and
# recovery, the JSON writer and schemas, the recorder thread; and the check
# of craned's files by the reference TypeScript reader (@mcap/core).
find_package(nlohmann_json 3 REQUIRED)

craned_unit_test(record_mcap_test
  SOURCES mcap_test.cpp json_test.cpp recorder_test.cpp
  LIBS craned_mcap nlohmann_json::nlohmann_json)

# push() allocates nothing (the allocation counter is left out of sanitizer builds).
if(TARGET craned_alloc_counter)
  craned_unit_test(record_alloc_test
    SOURCES alloc_test.cpp
    LIBS craned_mcap craned_alloc_counter)
endif()
