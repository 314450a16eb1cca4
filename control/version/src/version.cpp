#include "craned/version/version.hpp"

#include "craned_version_generated.hpp"

namespace craned::version {

const char* project_version() {
  return CRANED_VERSION;
}
const char* git_describe() {
  return CRANED_GIT_DESCRIBE;
}
const char* package_version() {
  return CRANED_PACKAGE_VERSION;
}

std::string version_line(const std::string& program) {
  return program + " " + project_version() + " (git " + git_describe() + ")";
}

}  // namespace craned::version
