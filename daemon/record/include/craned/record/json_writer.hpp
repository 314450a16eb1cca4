// A small JSON writer for the recorder's messages (the "json" message
// encoding of MCAP). Appends to a std::string the caller reuses, so a warm
// writer does not allocate.
//
// Numbers:
//   * double: the shortest text that reads back to the same double
//     (std::to_chars; strtod, std::from_chars, nlohmann::json and
//     JavaScript's JSON.parse all give the original bits back);
//   * float: the shortest text that reads back to the same float (strtof);
//   * integers exactly (JavaScript readers see integers beyond 2^53, e.g. ns
//     stamps, rounded; the MCAP log time is exact);
//   * non-finite values, which JSON has no literal for, as the strings
//     "NaN", "Infinity" and "-Infinity" (the form of the protobuf JSON
//     mapping); parse_json_number() reads them back. -0.0 is written "-0.0"
//     (a "-0" reads back as the integer 0 in some parsers).
// Strings are escaped per RFC 8259 (", \, control characters); other bytes
// are copied as they are (the caller passes UTF-8).
//
// Threads: the recorder thread (not real-time).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace craned::record {

class JsonWriter {
 public:
  explicit JsonWriter(std::string& out) : out_(out) {}

  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  /// The key of the next value inside an object.
  JsonWriter& key(std::string_view k);

  JsonWriter& value(double v);
  JsonWriter& value(float v);
  JsonWriter& value(std::int64_t v);
  JsonWriter& value(std::uint64_t v);
  JsonWriter& value(int v) { return value(static_cast<std::int64_t>(v)); }
  JsonWriter& value(unsigned v) { return value(static_cast<std::uint64_t>(v)); }
  JsonWriter& value(bool v);
  JsonWriter& value(std::string_view v);
  JsonWriter& value(const char* v) { return value(std::string_view(v)); }
  JsonWriter& null();

  /// key(k).value(v)
  template <typename T>
  JsonWriter& field(std::string_view k, const T& v) {
    key(k);
    return value(v);
  }

  /// Depth of open objects/arrays (0 when the message is complete).
  int depth() const { return depth_; }

 private:
  void separate();

  static constexpr int kMaxDepth = 32;
  std::string& out_;
  int depth_ = 0;
  bool first_[kMaxDepth + 1] = {true};
  bool after_key_ = false;
};

/// Reads a number as JsonWriter writes it: a JSON number, or one of the
/// strings "NaN", "Infinity", "-Infinity" (with or without the quotes).
/// nullopt for anything else.
std::optional<double> parse_json_number(std::string_view text);

}  // namespace craned::record
