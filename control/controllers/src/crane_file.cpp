#include "craned/controllers/crane_file.hpp"

#include <filesystem>

#include "craned/controllers/factory.hpp"

namespace craned {

CraneFile load_crane_file(const std::string& file) {
  return load_crane_file(file, {});
}

CraneFile load_crane_file(const std::string& file,
                          const std::function<void(CraneParams&)>& adjust) {
  config::MapReader root = config::MapReader::from_file(file);
  CraneFile c;
  c.file = file;
  {
    config::MapReader section = root.map("crane");
    c.crane = read_crane_params(section);
  }
  if (adjust) adjust(c.crane);
  c.controllers = read_controllers_config(root, c.crane);
  root.finish();  // anything but the crane file's sections is an unknown key
  return c;
}

CraneFile read_crane_file_reference(config::MapReader& holder, const std::string& key,
                                    const std::string& base_dir, const config::MapReader& root) {
  const std::string named = holder.string(key);
  if (named.empty()) holder.fail(key, "must name the crane file (e.g. crane.yaml)");
  for (const char* section : kCraneFileSections) {
    if (root.has(section)) {
      root.fail(section, std::string("duplicate definition: the crane and its controllers are "
                                     "configured once, in the crane file named by ") +
                             holder.key_path(key) + " ('" + named + "'); remove this section");
    }
  }
  const std::filesystem::path p(named);
  const std::string file =
      p.is_absolute() || base_dir.empty() ? named : (std::filesystem::path(base_dir) / p).string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    holder.fail(key, "'" + named + "': no such file (" + file + ")");
  }
  const std::string from = holder.source() + ":" +
                           std::to_string(holder.node(key).Mark().line + 1) + ": " +
                           holder.key_path(key);
  try {
    return load_crane_file(file);
  } catch (const config::ConfigError& e) {
    throw config::ConfigError(e.key_path(), e.line(),
                              std::string(e.what()) + " (crane file named by " + from + ")");
  }
}

}  // namespace craned
