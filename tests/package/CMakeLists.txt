# The Debian package (cpack, dpkg -x, dpkg --root, systemd-analyze verify)
# and every tool's --version / --help. Neither uses DDS, sockets or real time.
if(CRANED_UNIT_TESTS_ONLY)
  return()
endif()
add_test(NAME package_deb
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR})
# 77: not root (dpkg --root); everything before that step has passed.
set_tests_properties(package_deb PROPERTIES LABELS "integration;package" SKIP_RETURN_CODE 77
                                            TIMEOUT 600)

get_property(_tools GLOBAL PROPERTY CRANED_MAN_TOOLS)
set(_exes)
foreach(t ${_tools} crane-drive-sim sick-sim)
  if(TARGET ${t})
    list(APPEND _exes ${t}=$<TARGET_FILE:${t}>)
  endif()
endforeach()
add_test(NAME tools_version_and_exit_codes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools_cli_test.sh ${PROJECT_SOURCE_DIR} ${_exes})
set_tests_properties(tools_version_and_exit_codes PROPERTIES LABELS "integration;package")
