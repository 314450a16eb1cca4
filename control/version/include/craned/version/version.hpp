// The version of this build: project(VERSION) of CMakeLists.txt and the
// `git describe` of the tree it was built from (regenerated at every build,
// cmake/version.cmake). Printed by every tool's --version, carried in the
// DDS STARTED event and the run summary. Not real-time (returns strings).
#pragma once

#include <string>

namespace craned::version {

/// project(VERSION), e.g. "0.1.0".
const char* project_version();
/// `git describe --always --dirty --tags` of the source tree at build time,
/// e.g. "d7b4196-dirty"; "unknown" when built outside git.
const char* git_describe();
/// The Debian package version, e.g. "0.1.0+git212.d7b4196".
const char* package_version();
/// One line: "PROGRAM 0.1.0 (git d7b4196)".
std::string version_line(const std::string& program);

}  // namespace craned::version
