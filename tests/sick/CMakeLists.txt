# SICK CoLa A: unit tests (codec, session logic, parameters), the integration
# test against sick-sim, and the libFuzzer target of the framer + parser.
craned_unit_test(test_sick
  SOURCES cola_codec_test.cpp session_test.cpp config_test.cpp
  LIBS craned_drivers_sick craned_config Threads::Threads)

# Allocation checks (the allocation counter is left out of sanitizer builds).
if(TARGET craned_alloc_counter)
  craned_unit_test(test_sick_alloc
    SOURCES alloc_test.cpp
    LIBS craned_drivers_sick craned_config craned_alloc_counter Threads::Threads)
  craned_integration_test(test_sick_rt_alloc
    SOURCES rt_alloc_test.cpp
    LIBS craned_drivers_sick craned_config craned_alloc_counter Threads::Threads)
  if(TARGET test_sick_rt_alloc AND TARGET sick-sim)
    add_dependencies(test_sick_rt_alloc sick-sim)
  endif()
endif()

craned_integration_test(test_sick_integration
  SOURCES integration_test.cpp
  LIBS craned_drivers_sick craned_config Threads::Threads)
if(TARGET test_sick_integration AND TARGET sick-sim)
  add_dependencies(test_sick_integration sick-sim)
endif()

# sick-sim --replay: recorded foxglove.LaserScan messages to the driver (issue 14).
craned_integration_test(test_sick_replay
  SOURCES replay_test.cpp
  LIBS craned_drivers_sick craned_config craned_mcap Threads::Threads)
if(TARGET test_sick_replay AND TARGET sick-sim)
  add_dependencies(test_sick_replay sick-sim)
endif()

# Fuzz targets (tests/fuzz/cola_*): only with clang and -DCRANED_FUZZ=ON.
# The codec sources are compiled into the target itself so that libFuzzer's
# coverage instrumentation sees them. Shared with the CAN fuzz targets.
if(NOT DEFINED CRANED_FUZZ)
  option(CRANED_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
endif()
if(CRANED_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(fuzz_dir ${PROJECT_SOURCE_DIR}/tests/fuzz)
  add_executable(cola_fuzz ${fuzz_dir}/cola_fuzz.cpp ${PROJECT_SOURCE_DIR}/drivers/sick/src/cola.cpp
                           ${PROJECT_SOURCE_DIR}/drivers/sick/src/session.cpp)
  target_include_directories(cola_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/drivers/include
                                               ${PROJECT_SOURCE_DIR}/drivers/sick/include)
  target_compile_options(cola_fuzz PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(cola_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  # A bounded smoke run (a fixed number of inputs, not a time) for ctest -L fuzz.
  # New inputs go to the build tree, never into the checked-in seed corpus.
  add_test(NAME cola_fuzz_smoke
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
                   $<TARGET_FILE:cola_fuzz> -runs=50000 -max_len=20000 -dict=${fuzz_dir}/cola.dict
                   ${CMAKE_CURRENT_BINARY_DIR}/cola_corpus ${fuzz_dir}/cola_corpus)
  set_tests_properties(cola_fuzz_smoke PROPERTIES LABELS fuzz)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/cola_corpus)
elseif(CRANED_FUZZ)
  message(STATUS "CRANED_FUZZ is ON but ${CMAKE_CXX_COMPILER_ID} is not clang: no cola_fuzz")
endif()
