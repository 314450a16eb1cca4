# libFuzzer targets for the CAN decoding (can_codec_fuzz, can_driver_fuzz).
# Include from tests/fuzz/CMakeLists.txt; built only with clang and
# -DCRANED_FUZZ=ON:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCRANED_FUZZ=ON -DCRANED_UNIT_TESTS_ONLY=ON
#   cmake --build build-fuzz --target can_codec_fuzz can_driver_fuzz
#   tools/fuzz                        # every fuzz target, CRANED_FUZZ_SECONDS each
option(CRANED_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(CRANED_FUZZ AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # Coverage and sanitizers for the code under test (libraries defined
  # elsewhere); whatever links them gets the sanitizer runtimes too.
  foreach(lib craned_drivers_canopen craned_canopen_sim)
    target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
    target_link_options(${lib} INTERFACE -fsanitize=address,undefined)
  endforeach()
  foreach(name can_codec_fuzz can_driver_fuzz)
    add_executable(${name} ${CMAKE_CURRENT_LIST_DIR}/${name}.cpp)
    target_link_libraries(${name} PRIVATE craned_canopen_sim)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
endif()
