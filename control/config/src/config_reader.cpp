#include "craned/config/config_reader.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "craned/config/template_check.hpp"

namespace craned::config {
namespace {

std::string format_number(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

std::string scalar_text(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a sequence";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}

struct Placeholder {
  int line;
  std::string path;
  std::string value;
};

void find_placeholders(const YAML::Node& n, const std::string& path,
                       std::vector<Placeholder>& out) {
  if (n.IsScalar()) {
    const std::string& v = n.Scalar();
    if (v.rfind(kTemplateMarker, 0) == 0) {
      out.push_back(
          {n.Mark().line >= 0 ? n.Mark().line + 1 : 0, path.empty() ? "(root)" : path, v});
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) {
      find_placeholders(n[i], path + "[" + std::to_string(i) + "]", out);
    }
  } else if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string key = it->first.IsScalar() ? it->first.Scalar() : "?";
      find_placeholders(it->second, path.empty() ? key : path + "." + key, out);
    }
  }
}

}  // namespace

void require_filled_in(const YAML::Node& root, const std::string& source) {
  std::vector<Placeholder> found;
  find_placeholders(root, "", found);
  if (found.empty()) return;
  std::string message = source + ": " + std::to_string(found.size()) +
                        (found.size() == 1 ? " value is" : " values are") +
                        " not filled in (this is the installed template: measure the crane and "
                        "set them, docs/commissioning.md):";
  for (const Placeholder& p : found) {
    message += "\n  " + source + ":" + std::to_string(p.line) + ": " + p.path +
               ": not filled in (" + p.value + ")";
  }
  throw ConfigError(found.front().path, found.front().line, message);
}

ConfigError::ConfigError(std::string path, int line, const std::string& message)
    : std::runtime_error(message), path_(std::move(path)), line_(line) {}

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  if (min_open ? !(v > min) : !(v >= min)) return false;
  if (max_open ? !(v < max) : !(v <= max)) return false;
  return true;
}

std::string Range::describe() const {
  const bool has_min = std::isfinite(min);
  const bool has_max = std::isfinite(max);
  if (has_min && has_max) {
    return std::string("must be in ") + (min_open ? "(" : "[") + format_number(min) + ", " +
           format_number(max) + (max_open ? ")" : "]");
  }
  if (has_min) return std::string("must be ") + (min_open ? "> " : ">= ") + format_number(min);
  if (has_max) return std::string("must be ") + (max_open ? "< " : "<= ") + format_number(max);
  return "must be a finite number";
}

MapReader::MapReader(const YAML::Node& node, std::string source, std::string path)
    : node_(node),
      source_(std::move(source)),
      path_(std::move(path)),
      used_(std::make_shared<std::set<std::string>>()) {
  if (!node_.IsMap()) {
    const int line = node_.Mark().line >= 0 ? node_.Mark().line + 1 : 0;
    const std::string where = path_.empty() ? "the document" : path_;
    throw ConfigError(path_, line,
                      source_ + ":" + std::to_string(line) + ": " + where +
                          " must be a mapping, got " + scalar_text(node_));
  }
  std::set<std::string> seen;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.IsScalar() ? it->first.Scalar() : "?";
    if (!seen.insert(key).second) {
      const int line = it->first.Mark().line + 1;
      throw ConfigError(
          key_path(key), line,
          source_ + ":" + std::to_string(line) + ": " + key_path(key) + ": duplicate key");
    }
  }
}

MapReader MapReader::from_file(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError("", 0, file + ": cannot open the file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return from_string(buffer.str(), file);
}

MapReader MapReader::from_string(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(
        "", e.mark.line + 1,
        source + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  require_filled_in(root, source);
  return MapReader(root, source, "");
}

std::string MapReader::key_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

int MapReader::line_of(const std::string& key) const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    if (it->first.IsScalar() && it->first.Scalar() == key) {
      const YAML::Mark m = it->second.Mark();
      if (m.line >= 0) return m.line + 1;
      return it->first.Mark().line + 1;
    }
  }
  const YAML::Mark m = node_.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

void MapReader::fail(const std::string& key, const std::string& message) const {
  const int line = line_of(key);
  throw ConfigError(key_path(key), line,
                    source_ + ":" + std::to_string(line) + ": " + key_path(key) + ": " + message);
}

bool MapReader::has(const std::string& key) const {
  const YAML::Node& cnode = node_;
  return static_cast<bool>(cnode[key]);
}

YAML::Node MapReader::require(const std::string& key) {
  const YAML::Node& cnode = node_;
  YAML::Node n = cnode[key];
  if (!n) {
    const int line = node_.Mark().line >= 0 ? node_.Mark().line + 1 : 0;
    throw ConfigError(
        key_path(key), line,
        source_ + ":" + std::to_string(line) + ": " + key_path(key) + ": required key is missing");
  }
  used_->insert(key);
  return n;
}

double MapReader::number(const std::string& key, Range range) {
  const YAML::Node n = require(key);
  double v = 0.0;
  if (!n.IsScalar()) fail(key, "must be a number, got " + scalar_text(n));
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(key, "must be a number, got " + scalar_text(n));
  }
  if (!std::isfinite(v)) fail(key, "must be finite, got " + scalar_text(n));
  if (!range.contains(v)) fail(key, range.describe() + ", got " + format_number(v));
  return v;
}

double MapReader::number_or(const std::string& key, double fallback, Range range) {
  return has(key) ? number(key, range) : fallback;
}

std::int64_t MapReader::integer(const std::string& key, std::int64_t min, std::int64_t max) {
  const YAML::Node n = require(key);
  std::int64_t v = 0;
  if (!n.IsScalar()) fail(key, "must be an integer, got " + scalar_text(n));
  try {
    v = n.as<std::int64_t>();
  } catch (const YAML::Exception&) {
    fail(key, "must be an integer, got " + scalar_text(n));
  }
  if (v < min || v > max) {
    fail(key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " +
                  std::to_string(v));
  }
  return v;
}

std::int64_t MapReader::integer_or(const std::string& key, std::int64_t fallback, std::int64_t min,
                                   std::int64_t max) {
  return has(key) ? integer(key, min, max) : fallback;
}

bool MapReader::boolean(const std::string& key) {
  const YAML::Node n = require(key);
  if (!n.IsScalar()) fail(key, "must be true or false, got " + scalar_text(n));
  const std::string& s = n.Scalar();
  if (s == "true") return true;
  if (s == "false") return false;
  fail(key, "must be true or false, got " + scalar_text(n));
}

bool MapReader::boolean_or(const std::string& key, bool fallback) {
  return has(key) ? boolean(key) : fallback;
}

std::string MapReader::string(const std::string& key) {
  const YAML::Node n = require(key);
  if (!n.IsScalar()) fail(key, "must be a string, got " + scalar_text(n));
  return n.Scalar();
}

std::string MapReader::string_or(const std::string& key, const std::string& fallback) {
  return has(key) ? string(key) : fallback;
}

std::string MapReader::choice(const std::string& key, std::initializer_list<const char*> choices) {
  const std::string v = string(key);
  std::string list;
  for (const char* c : choices) {
    if (v == c) return v;
    list += list.empty() ? "" : ", ";
    list += c;
  }
  fail(key, "must be one of " + list + ", got '" + v + "'");
}

std::string MapReader::choice_or(const std::string& key, const std::string& fallback,
                                 std::initializer_list<const char*> choices) {
  return has(key) ? choice(key, choices) : fallback;
}

std::vector<double> MapReader::numbers(const std::string& key, Range range, std::size_t min_size,
                                       std::size_t max_size) {
  const YAML::Node n = require(key);
  if (!n.IsSequence()) fail(key, "must be a sequence of numbers, got " + scalar_text(n));
  if (n.size() < min_size || n.size() > max_size) {
    fail(key, "must have " + std::to_string(min_size) + " to " + std::to_string(max_size) +
                  " elements, got " + std::to_string(n.size()));
  }
  std::vector<double> out;
  out.reserve(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0.0;
    const std::string where = "element " + std::to_string(i) + " ";
    try {
      v = n[i].as<double>();
    } catch (const YAML::Exception&) {
      fail(key, where + "must be a number, got " + scalar_text(n[i]));
    }
    if (!range.contains(v)) fail(key, where + range.describe() + ", got " + format_number(v));
    out.push_back(v);
  }
  return out;
}

MapReader MapReader::map(const std::string& key) {
  const YAML::Node n = require(key);
  if (!n.IsMap()) fail(key, "must be a mapping, got " + scalar_text(n));
  return MapReader(n, source_, key_path(key));
}

std::vector<MapReader> MapReader::maps(const std::string& key) {
  const YAML::Node n = require(key);
  if (!n.IsSequence()) fail(key, "must be a sequence of mappings, got " + scalar_text(n));
  std::vector<MapReader> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = key_path(key) + "[" + std::to_string(i) + "]";
    out.emplace_back(n[i], source_, p);
  }
  return out;
}

YAML::Node MapReader::node(const std::string& key) {
  return require(key);
}

void MapReader::finish() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.IsScalar() ? it->first.Scalar() : "?";
    if (used_->count(key) == 0) {
      const int line = it->first.Mark().line + 1;
      throw ConfigError(
          key_path(key), line,
          source_ + ":" + std::to_string(line) + ": " + key_path(key) + ": unknown key");
    }
  }
}

}  // namespace craned::config
