# craned_service: systemd integration (sd_notify, the watchdog gate, logging
# to the journal), and the unit as configured for the tests. The install
# rules of the unit, the sysusers file and <etc>/craned: cmake/install.cmake.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
include(GNUInstallDirs)

add_library(craned_service
  src/notify.cpp
  src/watchdog_gate.cpp
  src/logging.cpp)
target_include_directories(craned_service PUBLIC include)
target_link_libraries(craned_service PUBLIC spdlog::spdlog PRIVATE PkgConfig::LIBSYSTEMD)

# ---- the unit for the tests ----------------------------------------------
# cmake/install.cmake installs the unit, the sysusers file and <etc>/craned
# for the prefix given at install time. The copy generated here, for the
# configured CMAKE_INSTALL_PREFIX, is what tests/daemon/service verifies as
# "the installed unit" (the package test verifies the packaged one).
set(CRANED_CONFIG_DIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/craned)
file(READ ${PROJECT_SOURCE_DIR}/systemd/craned.service _unit)
string(REPLACE "/usr/bin/craned" "${CMAKE_INSTALL_FULL_BINDIR}/craned" _unit "${_unit}")
string(REPLACE "/etc/craned" "${CRANED_CONFIG_DIR}" _unit "${_unit}")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/craned.service CONTENT "${_unit}")
set_property(GLOBAL PROPERTY CRANED_INSTALLED_UNIT ${CMAKE_CURRENT_BINARY_DIR}/craned.service)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/systemd/craned.service)
