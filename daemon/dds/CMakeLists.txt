# craned on DDS: the IDL (craned.idl -> C types via idlc), the records the
# real-time loop exchanges with the DDS threads, the command validator, and
# DdsBridge (publisher + command reader threads). See DEVELOPERS.md.
find_package(CycloneDDS REQUIRED)
find_package(OpenSSL REQUIRED)  # the CN of a certificate (tools' default sender)
include(GNUInstallDirs)

# craned.idl -> craned.h / craned.c, compiled into a static library. The
# project's C++-only warning flags are removed for this C code.
idlc_generate(TARGET craned_dds_idl_gen FILES craned.idl WARNINGS no-implicit-extensibility)
add_library(craned_dds_idl STATIC ${CMAKE_CURRENT_BINARY_DIR}/craned.c)
add_dependencies(craned_dds_idl craned_dds_idl_gen)
target_include_directories(craned_dds_idl PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(craned_dds_idl PUBLIC CycloneDDS::ddsc)
get_target_property(_idl_options craned_dds_idl COMPILE_OPTIONS)
if(_idl_options)
  list(REMOVE_ITEM _idl_options -Wnon-virtual-dtor -Wold-style-cast)
  set_target_properties(craned_dds_idl PROPERTIES COMPILE_OPTIONS "${_idl_options}")
endif()

# Header-only: the records and queues shared with the real-time loop (no DDS).
add_library(craned_dds_records INTERFACE)
target_include_directories(craned_dds_records INTERFACE include)
target_link_libraries(craned_dds_records INTERFACE craned_records craned_rt)

add_library(craned_dds
  src/records.cpp
  src/participant.cpp
  src/command_validator.cpp
  src/bridge.cpp
  src/settings.cpp
  src/json.cpp
  src/event_hub.cpp
  src/journal.cpp)
target_include_directories(craned_dds PUBLIC include)
target_link_libraries(craned_dds PUBLIC craned_dds_records craned_dds_idl craned_config craned_json
                                 CycloneDDS::ddsc spdlog::spdlog Threads::Threads
                          PRIVATE OpenSSL::Crypto)
# Cyclone's DDS Security plugins (Debian: libddsc0debian ships them in a
# folder of their own, not on the loader's path): loaded by absolute path.
if(TARGET CycloneDDS::dds_security_auth)
  get_target_property(_auth_lib CycloneDDS::dds_security_auth LOCATION)
  get_filename_component(CRANED_SECURITY_PLUGIN_DIR "${_auth_lib}" DIRECTORY)
else()
  set(CRANED_SECURITY_PLUGIN_DIR "${CMAKE_INSTALL_FULL_LIBDIR}")
endif()
# Where the tools look for the default Cyclone configuration (loopback).
target_compile_definitions(craned_dds PRIVATE
  CRANED_SOURCE_DDS_CONFIG="${PROJECT_SOURCE_DIR}/config/cyclonedds.xml"
  CRANED_INSTALLED_DDS_CONFIG="${CMAKE_INSTALL_FULL_SYSCONFDIR}/craned/cyclonedds.xml"
  CRANED_SECURITY_PLUGIN_DIR="${CRANED_SECURITY_PLUGIN_DIR}")

# The PKI tool of DDS Security (docs/security.md) is installed by
# cmake/install.cmake (with its version line).
