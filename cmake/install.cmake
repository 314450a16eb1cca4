# What `cmake --install` and the Debian package (cmake/package.cmake,
# tools/package) put on the crane PC. Included last by CMakeLists.txt.
#
# Paths follow the prefix given AT INSTALL TIME (cmake --install --prefix P,
# or CPack's /usr): prefix /usr puts the configuration in /etc/craned (as
# GNUInstallDirs does), any other prefix P in P/etc/craned, and the unit's
# ExecStart and --config are rewritten to match (cmake/install_files.cmake).
#
#   bin/                     craned and the operator's tools (the list below)
#   lib/systemd/system/      craned.service
#   lib/sysusers.d/          craned.conf (the system user craned)
#   <etc>/craned/            craned.yaml, crane.yaml: the HARDWARE TEMPLATE
#                            (config/template/: refuses to start until its
#                            FILL-IN values are set), cyclonedds.xml (loopback)
#   share/doc/craned/        README, DEVELOPERS, docs/*.md and plots,
#                            commissioning.md; examples/: the simulated crane
#                            of the source tree (config/), which runs as is
#   share/man/man1/          a man page per tool, from its --help (help2man)
#
# `cmake --install` over an existing <etc>/craned never overwrites an edited
# file: the new one lands beside it as FILE.new (the package: dpkg's conffiles).
if(CRANED_UNIT_TESTS_ONLY)
  return()
endif()
include(GNUInstallDirs)

# The operator's tools. Not installed: the simulators (crane-drive-sim,
# sick-sim: they would answer on the crane's own CAN bus / scanner port) and
# the test and fuzz executables.
set(CRANED_INSTALLED_TOOLS
    crane-monitor crane-cmd crane-learn crane-scenario crane-brake crane-limit crane-move
    crane-bench crane-plot crane-stops crane-replay)
set(_installed)
foreach(tool ${CRANED_INSTALLED_TOOLS})
  if(TARGET ${tool})
    install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
    list(APPEND _installed ${tool})
  endif()
endforeach()
# craned itself: daemon/app; craned-pki: daemon/dds (a script: its version
# line is written into the installed copy, cmake/install_files.cmake).
set(CRANED_MAN_TOOLS craned ${_installed})

# ---- man pages from --help / --version (Debian's help2man) ----------------
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(_man_dir ${PROJECT_BINARY_DIR}/man)
  file(MAKE_DIRECTORY ${_man_dir})
  set(_pages)
  foreach(tool ${CRANED_MAN_TOOLS})
    # gzip -9n: Debian policy 12.1 (compressed, no timestamp in the header).
    add_custom_command(
      OUTPUT ${_man_dir}/${tool}.1.gz
      COMMAND ${HELP2MAN} --no-info --no-discard-stderr --section=1
              --source=craned --manual=craned --output=${_man_dir}/${tool}.1
              $<TARGET_FILE:${tool}>
      COMMAND gzip -9nf ${_man_dir}/${tool}.1
      DEPENDS ${tool}
      COMMENT "man page ${tool}.1 (help2man)"
      VERBATIM)
    list(APPEND _pages ${_man_dir}/${tool}.1.gz)
  endforeach()
  # craned-pki is a script: help2man runs the source copy, with the project's
  # version (the installed copy prints the same, cmake/install_files.cmake).
  set(_pki ${PROJECT_SOURCE_DIR}/tools/craned-pki)
  add_custom_command(
    OUTPUT ${_man_dir}/craned-pki.1.gz
    COMMAND ${HELP2MAN} --no-info --no-discard-stderr --section=1 --source=craned
            --manual=craned --version-string=${PROJECT_VERSION}
            --output=${_man_dir}/craned-pki.1 ${_pki}
    COMMAND gzip -9nf ${_man_dir}/craned-pki.1
    DEPENDS ${_pki}
    COMMENT "man page craned-pki.1 (help2man)"
    VERBATIM)
  list(APPEND _pages ${_man_dir}/craned-pki.1.gz)
  add_custom_target(craned_man_pages ALL DEPENDS ${_pages})
  install(FILES ${_pages} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(WARNING "help2man not found (tools/deps installs it): no man pages; the Debian "
                  "package needs them (tools/package refuses to build without)")
endif()
set_property(GLOBAL PROPERTY CRANED_MAN_TOOLS "${CRANED_MAN_TOOLS}")

# `cmake --build build --target craned_tools`: craned, every tool and the
# simulators in build/bin (what tools/demo builds), without the tests.
add_custom_target(craned_tools)
foreach(t ${CRANED_MAN_TOOLS} crane-drive-sim sick-sim)
  if(TARGET ${t})
    add_dependencies(craned_tools ${t})
  endif()
endforeach()

# ---- the unit, sysusers, /etc/craned, docs and examples -------------------
get_property(_version_cmake GLOBAL PROPERTY CRANED_VERSION_CMAKE)
install(CODE "
set(CRANED_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
set(CRANED_VERSION_CMAKE \"${_version_cmake}\")
set(CRANED_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
set(CRANED_DOCDIR \"${CMAKE_INSTALL_DATAROOTDIR}/doc/craned\")
")
install(SCRIPT ${PROJECT_SOURCE_DIR}/cmake/install_files.cmake)
