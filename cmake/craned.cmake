# Helpers shared by every CMakeLists.txt of the project.

# add_subdirectory for each listed folder that has a CMakeLists.txt.
macro(craned_add_subdirectories)
  foreach(dir ${ARGN})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
endmacro()

# A GoogleTest executable in build/bin/ whose TESTs are registered with ctest
# under `label` plus any LABELS given.
function(craned_gtest_executable name label)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE CRANED_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             CRANED_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
                       PROPERTIES LABELS "${label};${T_LABELS}")
endfunction()

# craned_unit_test(NAME SOURCES a.cpp b.cpp LIBS lib1 lib2 [LABELS extra])
# Label "unit": these run again under ASan/UBSan.
function(craned_unit_test name)
  craned_gtest_executable(${name} unit ${ARGN})
endfunction()

# craned_integration_test(NAME SOURCES ... LIBS ...): label "integration";
# not built for the sanitizer pass.
function(craned_integration_test name)
  if(NOT CRANED_UNIT_TESTS_ONLY)
    craned_gtest_executable(${name} integration ${ARGN})
  endif()
endfunction()
