# craned_service: systemd integration (sd_notify, the watchdog gate, logging
# to the journal) and the install rules of the unit, the sysusers file and
# the configuration under <sysconfdir>/craned.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
include(GNUInstallDirs)

add_library(craned_service
  src/notify.cpp
  src/watchdog_gate.cpp
  src/logging.cpp)
target_include_directories(craned_service PUBLIC include)
target_link_libraries(craned_service PUBLIC spdlog::spdlog PRIVATE PkgConfig::LIBSYSTEMD)

# ---- install ------------------------------------------------------------
# Paths are fixed at configure time: choose -DCMAKE_INSTALL_PREFIX then (not
# `cmake --install --prefix`). Prefix /usr gives /usr/bin/craned,
# /usr/lib/systemd/system/craned.service, /usr/lib/sysusers.d/craned.conf and
# /etc/craned/ (GNUInstallDirs maps the sysconfdir of /usr to /etc); the
# default /usr/local gives /usr/local/bin and /usr/local/etc/craned.
# The unit in systemd/ is written for prefix /usr (ExecStart=/usr/bin/craned,
# configuration in /etc/craned). For another prefix the installed copy gets
# that prefix's bindir and sysconfdir instead.
set(CRANED_CONFIG_DIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/craned)
file(READ ${PROJECT_SOURCE_DIR}/systemd/craned.service _unit)
string(REPLACE "/usr/bin/craned" "${CMAKE_INSTALL_FULL_BINDIR}/craned" _unit "${_unit}")
string(REPLACE "/etc/craned" "${CRANED_CONFIG_DIR}" _unit "${_unit}")
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/craned.service CONTENT "${_unit}")
# For tests/daemon/service (systemd-analyze verify of the installed copy).
set_property(GLOBAL PROPERTY CRANED_INSTALLED_UNIT ${CMAKE_CURRENT_BINARY_DIR}/craned.service)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/systemd/craned.service)

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/craned.service
        DESTINATION lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/systemd/craned.sysusers
        DESTINATION lib/sysusers.d RENAME craned.conf)
install(FILES ${PROJECT_SOURCE_DIR}/config/craned.yaml
              ${PROJECT_SOURCE_DIR}/config/crane.yaml
              ${PROJECT_SOURCE_DIR}/config/cyclonedds.xml
              ${PROJECT_SOURCE_DIR}/config/safe-distance.yaml
              ${PROJECT_SOURCE_DIR}/config/safe-distance-ua.yaml
              ${PROJECT_SOURCE_DIR}/config/safe-distance-fast.yaml
              ${PROJECT_SOURCE_DIR}/config/craned-hw.yaml
        DESTINATION ${CRANED_CONFIG_DIR})
