# craned_version: the version of this build (project(VERSION) and
# `git describe`), for every tool's --version, the DDS STARTED event and the
# run summary. The header is regenerated at every build (cmake/version.cmake;
# rewritten only when it changes), so a new commit changes --version without
# a re-configure, and only version.cpp recompiles.
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${_gen})
add_custom_target(craned_version_header
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT_DIR=${_gen}
          -DPROJECT_VERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${_gen}/craned_version_generated.hpp ${_gen}/craned_version.cmake
  COMMENT "craned version (git describe)"
  VERBATIM)
add_library(craned_version src/version.cpp)
add_dependencies(craned_version craned_version_header)
target_include_directories(craned_version PUBLIC include PRIVATE ${_gen})
# For CPack (cmake/package.cmake reads the package version at cpack time).
set_property(GLOBAL PROPERTY CRANED_VERSION_CMAKE ${_gen}/craned_version.cmake)
