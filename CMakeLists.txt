cmake_minimum_required(VERSION 3.25)
project(craned VERSION 0.1.0 LANGUAGES C CXX)

# craned: a real-time servo daemon that brakes a bridge crane in front of
# obstacles without swinging its load. See README.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# Every executable lands in build/bin/, libraries and plugins in build/lib/.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

option(CRANED_WERROR "Treat warnings as errors (on in CI)" OFF)
option(CRANED_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CRANED_UNIT_TESTS_ONLY "Build only the libraries and unit tests (sanitizer pass)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
                    -Wcast-align -Wnull-dereference -Wdouble-promotion -Wformat=2)
if(CRANED_WERROR)
  add_compile_options(-Werror)
endif()
if(CRANED_SANITIZE)
  # The instrumentation makes GCC 12's -Wmaybe-uninitialized report false
  # positives inside libstdc++ (std::regex at -O1); the Release build keeps
  # the warning, as an error under CRANED_WERROR.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all
                      -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(Threads REQUIRED)

enable_testing()
include(GoogleTest)
include(cmake/craned.cmake)

add_subdirectory(control)
add_subdirectory(drivers)
add_subdirectory(daemon)
add_subdirectory(tools)
add_subdirectory(tests)

include(cmake/install.cmake)  # what cmake --install and the Debian package install
include(cmake/package.cmake)  # the Debian package (CPack DEB; tools/package)
