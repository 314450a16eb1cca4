# The libFuzzer target of the MCAP reader (mcap_reader_fuzz) and the program
# that writes its seed corpus (mcap_fuzz_seeds, any build). Included from
# tests/fuzz/CMakeLists.txt.
if(TARGET craned_mcap AND NOT CRANED_SANITIZE)
  add_executable(mcap_fuzz_seeds ${CMAKE_CURRENT_LIST_DIR}/mcap_fuzz_seeds.cpp)
  target_link_libraries(mcap_fuzz_seeds PRIVATE craned_mcap)
endif()
if(CRANED_FUZZ AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # The reader's sources compiled into the target, so that libFuzzer's
  # coverage instrumentation sees them.
  set(record_dir ${PROJECT_SOURCE_DIR}/daemon/record)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
  add_executable(mcap_reader_fuzz ${CMAKE_CURRENT_LIST_DIR}/mcap_reader_fuzz.cpp
                                  ${record_dir}/src/records.cpp ${record_dir}/src/reader.cpp
                                  ${record_dir}/src/attachment.cpp)
  target_include_directories(mcap_reader_fuzz PRIVATE ${record_dir}/include)
  target_link_libraries(mcap_reader_fuzz PRIVATE PkgConfig::ZSTD)
  target_compile_options(mcap_reader_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(mcap_reader_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  # A bounded smoke run (a number of inputs, not a time) for ctest -L fuzz.
  add_test(NAME mcap_reader_fuzz_smoke
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
                   $<TARGET_FILE:mcap_reader_fuzz> -runs=20000 -max_len=20000
                   -dict=${CMAKE_CURRENT_LIST_DIR}/mcap_reader.dict
                   ${CMAKE_CURRENT_BINARY_DIR}/mcap_reader_corpus
                   ${CMAKE_CURRENT_LIST_DIR}/mcap_reader_corpus)
  set_tests_properties(mcap_reader_fuzz_smoke PROPERTIES LABELS fuzz)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/mcap_reader_corpus)
endif()
