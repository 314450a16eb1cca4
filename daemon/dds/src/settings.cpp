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

  s.duplicate_check_s = r.number_or("duplicate_check_s", 3.0);
  if (!(s.duplicate_check_s >= 0.0 && s.duplicate_check_s <= 60.0)) {
    r.fail("duplicate_check_s", std::to_string(s.duplicate_check_s) + ": must be in [0, 60] s");
  }

  if (r.has("commands")) {
    config::MapReader c = r.map("commands");
    s.max_per_second = static_cast<std::uint32_t>(c.integer_or("max_per_second", 5, 1, 1000));
    s.max_senders = static_cast<std::uint32_t>(c.integer_or("max_senders", 64, 1, 100000));
    s.sequence_window =
        static_cast<std::uint32_t>(c.integer_or("sequence_window", 60000, 1, 1'000'000'000));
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

  if (r.has("security")) {
    config::MapReader sec = r.map("security");
    const std::filesystem::path base = std::filesystem::path(r.source()).parent_path();
    // A relative path is relative to this YAML file; every file must exist.
    const auto path_of = [&](const char* key, bool required) -> std::string {
      if (!required && !sec.has(key)) return "";
      std::filesystem::path p = sec.string(key);
      if (p.is_relative()) p = base / p;
      std::error_code e;
      if (!std::filesystem::is_regular_file(p, e)) {
        sec.fail(key, "\"" + p.string() + "\": no such file");
      }
      return p.string();
    };
    SecurityFiles f;
    f.identity_ca = path_of("identity_ca", true);
    f.permissions_ca = path_of("permissions_ca", true);
    f.governance = path_of("governance", true);
    f.certificate = path_of("certificate", true);
    f.private_key = path_of("private_key", true);
    f.permissions = path_of("permissions", true);
    f.crl = path_of("crl", false);
    f.plugin_dir = sec.string_or("plugin_dir", default_security_plugin_dir());
    try {
      check_security_files(f, "dds.security");
    } catch (const std::exception& e) {
      sec.fail("plugin_dir", e.what());
    }
    sec.finish();
    s.security = f;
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
  c.commands.max_senders = s.max_senders;
  c.commands.sequence_window = s.sequence_window;
  c.security = s.security;
  c.duplicate_check_s = s.duplicate_check_s;
  return c;
}

}  // namespace craned::dds
