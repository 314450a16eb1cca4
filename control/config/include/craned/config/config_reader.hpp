// Strict reading of YAML configuration: every value is required unless a
// default is given, must have the right type, be finite and lie in its range,
// and every key present must be known. Errors name the file, line, key path
// and offending value. Used at start-up only (never in the real-time cycle).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <initializer_list>
#include <limits>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace craned::config {

/// A configuration error. what() reads like
/// "config/crane.yaml:4: crane.rope_length_m = -1.6: must be > 0".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string path, int line, const std::string& message);
  const std::string& key_path() const { return path_; }
  int line() const { return line_; }  // 1-based, 0 when unknown

 private:
  std::string path_;
  int line_;
};

/// An interval a number must lie in; open or closed at each end.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
  static Range non_negative() {
    return {0.0, std::numeric_limits<double>::infinity(), false, false};
  }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }

  bool contains(double v) const;
  std::string describe() const;  // "must be > 0", "must be in [1, 100]"
};

/// Reads one YAML mapping, remembering which keys were used so that
/// finish() can reject unknown ones.
class MapReader {
 public:
  /// `source` is the file name used in messages; `path` the key path of `node`
  /// ("" for the document root).
  MapReader(const YAML::Node& node, std::string source, std::string path);
  /// Loads a file and reads its root mapping. Throws ConfigError when the file
  /// is missing or is not valid YAML.
  static MapReader from_file(const std::string& file);
  static MapReader from_string(const std::string& text, const std::string& source);

  bool has(const std::string& key) const;
  double number(const std::string& key, Range range = Range::any());
  double number_or(const std::string& key, double fallback, Range range = Range::any());
  std::int64_t integer(const std::string& key, std::int64_t min, std::int64_t max);
  std::int64_t integer_or(const std::string& key, std::int64_t fallback, std::int64_t min,
                          std::int64_t max);
  bool boolean(const std::string& key);
  bool boolean_or(const std::string& key, bool fallback);
  std::string string(const std::string& key);
  std::string string_or(const std::string& key, const std::string& fallback);
  /// A string that must be one of `choices`.
  std::string choice(const std::string& key, std::initializer_list<const char*> choices);
  std::string choice_or(const std::string& key, const std::string& fallback,
                        std::initializer_list<const char*> choices);
  /// A sequence of numbers, each in `range`; `min_size`..`max_size` elements.
  std::vector<double> numbers(const std::string& key, Range range, std::size_t min_size,
                              std::size_t max_size);
  /// A nested mapping; call finish() on it too.
  MapReader map(const std::string& key);
  /// A sequence of mappings.
  std::vector<MapReader> maps(const std::string& key);
  /// The raw node, for a caller that validates it itself (marks the key used).
  YAML::Node node(const std::string& key);

  /// Throws for the first key that was never read.
  void finish() const;

  /// Throws a ConfigError about `key` (its line and path), e.g. for a rule
  /// that ties two values together.
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  std::string key_path(const std::string& key) const;
  const std::string& path() const { return path_; }
  const std::string& source() const { return source_; }

 private:
  YAML::Node require(const std::string& key);
  int line_of(const std::string& key) const;

  YAML::Node node_;
  std::string source_;
  std::string path_;
  std::shared_ptr<std::set<std::string>> used_;
};

}  // namespace craned::config
