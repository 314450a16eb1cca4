# The Debian package, built by CPack's DEB generator (tools/package):
# craned_<version>_amd64.deb.
#
# Why CPack and not debian/ + dpkg-buildpackage: the package is made from the
# same install rules as `cmake --install` (cmake/install.cmake), from the
# build tree the tests ran on, with no second description of the build to
# keep in step; dpkg-shlibdeps still computes the library dependencies. What
# debhelper would add is written out in tools/deb/: the conffiles and the
# maintainer scripts (the snippets dh_installsysusers and dh_installsystemd
# --no-start --no-restart-after-upgrade generate).
#
# The version: X.Y.Z of project(VERSION) when HEAD is tag vX.Y.Z, else
# X.Y.Z+git<commits>.<describe> (cmake/version.cmake), read at cpack time from
# the build (so a new commit needs a build, not a re-configure).
if(CRANED_UNIT_TESTS_ONLY)
  return()
endif()

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME craned)
set(CPACK_PACKAGE_VENDOR "craned")
set(CPACK_PACKAGE_CONTACT "craned maintainers <craned@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "real-time servo daemon: anti-swing braking of a bridge crane")
set(CPACK_PACKAGE_DESCRIPTION
    "craned drives the trolley of a bridge crane over CANopen (CiA 402), reads a swing\n"
    "encoder (CiA 406) and a 2D lidar (SICK CoLa A), and brakes the trolley in front of\n"
    "people and vehicles without swinging its load (an anti-swing braking MPC and a\n"
    "learned safe distance). It publishes its state and takes commands over DDS.\n"
    "It is NOT a certified safety controller (docs/commissioning.md).\n"
    "The installed /etc/craned/craned.yaml is a template that refuses to start until\n"
    "it is filled in.")
string(REPLACE ";" "" CPACK_PACKAGE_DESCRIPTION "${CPACK_PACKAGE_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})  # replaced at cpack time (package_config.cmake)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/package)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # craned_<version>_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# systemd-sysusers and deb-systemd-helper are called by the maintainer scripts.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, init-system-helpers (>= 1.54~), openssl")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "gnuplot-nox, can-utils")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "linux-image-rt-amd64")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/tools/deb/conffiles
    ${PROJECT_SOURCE_DIR}/tools/deb/postinst
    ${PROJECT_SOURCE_DIR}/tools/deb/prerm
    ${PROJECT_SOURCE_DIR}/tools/deb/postrm)
get_property(_version_cmake GLOBAL PROPERTY CRANED_VERSION_CMAKE)
set(CRANED_VERSION_CMAKE_FILE ${_version_cmake})
configure_file(${PROJECT_SOURCE_DIR}/cmake/package_config.cmake.in
               ${PROJECT_BINARY_DIR}/CPackProjectConfig.cmake @ONLY)
set(CPACK_PROJECT_CONFIG_FILE ${PROJECT_BINARY_DIR}/CPackProjectConfig.cmake)
include(CPack)
