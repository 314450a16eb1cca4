# Install-time part of cmake/install.cmake: runs inside `cmake --install`
# (and CPack's staging install), where CMAKE_INSTALL_PREFIX is the prefix of
# THIS installation and file(INSTALL) honours DESTDIR. Set by install(CODE):
# CRANED_SOURCE_DIR, CRANED_VERSION_CMAKE, CRANED_BINDIR, CRANED_DOCDIR.
set(_src "${CRANED_SOURCE_DIR}")
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_etc "/etc")
else()
  set(_etc "${CMAKE_INSTALL_PREFIX}/etc")
endif()
set(_confdir "${_etc}/craned")
set(_bindir "${CMAKE_INSTALL_PREFIX}/${CRANED_BINDIR}")
set(_stage "${CMAKE_CURRENT_BINARY_DIR}/craned-install-stage")
file(REMOVE_RECURSE "${_stage}")
file(MAKE_DIRECTORY "${_stage}")

# The unit (systemd/craned.service is written for prefix /usr).
file(READ "${_src}/systemd/craned.service" _unit)
string(REPLACE "/usr/bin/craned" "${_bindir}/craned" _unit "${_unit}")
string(REPLACE "/etc/craned" "${_confdir}" _unit "${_unit}")
file(WRITE "${_stage}/craned.service" "${_unit}")
file(INSTALL "${_stage}/craned.service" DESTINATION "${CMAKE_INSTALL_PREFIX}/lib/systemd/system")
file(INSTALL "${_src}/systemd/craned.sysusers" DESTINATION "${CMAKE_INSTALL_PREFIX}/lib/sysusers.d"
     RENAME craned.conf)

# craned-pki with its version line (the source copy asks git).
include("${CRANED_VERSION_CMAKE}" OPTIONAL)
file(READ "${_src}/tools/craned-pki" _pki)
string(REPLACE "craned_pki_version=\"\"" "craned_pki_version=\"${CRANED_PROJECT_VERSION} (git ${CRANED_GIT_DESCRIBE})\""
       _pki "${_pki}")
file(WRITE "${_stage}/craned-pki" "${_pki}")
file(INSTALL "${_stage}/craned-pki" DESTINATION "${_bindir}"
     FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                      WORLD_EXECUTE)

# The configuration: the hardware template. An existing, different file is
# kept; the new one goes beside it as FILE.new.
foreach(pair "config/template/craned.yaml;craned.yaml" "config/template/crane.yaml;crane.yaml"
             "config/cyclonedds.xml;cyclonedds.xml")
  list(GET pair 0 from)
  list(GET pair 1 name)
  set(dest "$ENV{DESTDIR}${_confdir}/${name}")
  if(EXISTS "${dest}")
    file(SHA256 "${dest}" _old)
    file(SHA256 "${_src}/${from}" _new)
    if(NOT _old STREQUAL _new)
      message(STATUS "Kept (edited): ${dest}; the new one is ${dest}.new")
      configure_file("${_src}/${from}" "${_stage}/${name}.new" COPYONLY)
      file(INSTALL "${_stage}/${name}.new" DESTINATION "${_confdir}"
           PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
      continue()
    endif()
  endif()
  file(INSTALL "${_src}/${from}" DESTINATION "${_confdir}" RENAME "${name}"
       PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
endforeach()

# Documentation and the examples (the simulated crane runs from there:
# craned --config /usr/share/doc/craned/examples/craned.yaml --clock sim ...).
set(_doc "${CMAKE_INSTALL_PREFIX}/${CRANED_DOCDIR}")
file(INSTALL "${_src}/README.md" "${_src}/DEVELOPERS.md" DESTINATION "${_doc}")
file(GLOB _docs "${_src}/docs/*.md" "${_src}/docs/*.png")
file(INSTALL ${_docs} DESTINATION "${_doc}")
file(GLOB _examples "${_src}/config/*.yaml" "${_src}/config/*.xml")
file(INSTALL ${_examples} DESTINATION "${_doc}/examples")
file(INSTALL "${_src}/config/scenarios" DESTINATION "${_doc}/examples")
if(EXISTS "${_src}/tools/deb/copyright")
  file(INSTALL "${_src}/tools/deb/copyright" DESTINATION "${_doc}")
endif()
