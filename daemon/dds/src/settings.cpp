#include "craned/dds/settings.hpp"

#include <filesystem>

namespace craned::dds {

DdsSettings read_dds_settings(config::MapReader& r) {
  DdsSettings s;
  s.domain_id = static_cast<std::uint32_t>(r.integer_or("domain_id", 0, 0, 230));

  s.crane_id = r.string_or("crane_id", kDefaultCraneId);
  if (const std::string problem = id_problem(s.crane_id); !problem.empty()) {
    r.fail("crane_id", "\"" + s.crane_id + "\": " + problem);
  }

  // A relative config_file is relative to the YAML file that names it.
  std::filesystem::path file = r.string("config_file");
  if (file.is_relative()) file = std::filesystem::path(r.source()).parent_path() / file;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    r.fail("config_file", "\"" + file.string() + "\": no such file");
  }
  s.config_file = file.string();

  if (r.has("commands")) {
    config::MapReader c = r.map("commands");
    s.max_per_second = static_cast<std::uint32_t>(c.integer_or("max_per_second", 5, 1, 1000));
    if (c.has("allowed_senders")) {
      const YAML::Node list = c.node("allowed_senders");
      if (!list.IsSequence()) c.fail("allowed_senders", "must be a list of sender names");
      for (const auto& item : list) {
        const std::string name = item.IsScalar() ? item.as<std::string>() : std::string();
        if (const std::string problem = id_problem(name); !problem.empty()) {
          c.fail("allowed_senders", "\"" + name + "\": " + problem);
        }
        s.allowed_senders.push_back(name);
      }
    }
    c.finish();
  }
  r.finish();
  return s;
}

DdsBridgeConfig make_bridge_config(const DdsSettings& s, double x_min_m, double x_max_m) {
  DdsBridgeConfig c;
  c.domain_id = s.domain_id;
  c.crane_id = s.crane_id;
  c.dds_config = file_config_uri(s.config_file, "dds.config_file");
  c.commands.x_min_m = x_min_m;
  c.commands.x_max_m = x_max_m;
  c.commands.max_per_second = s.max_per_second;
  c.commands.allowed_senders = s.allowed_senders;
  return c;
}

}  // namespace craned::dds
