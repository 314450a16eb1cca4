// A small reader of Prometheus' text exposition format (version 0.0.4), for
// the tests: every sample line "name{labels} value" into a map keyed by
// "name{labels}" exactly as printed, and the TYPE of every family. It fails
// (ADD_FAILURE) on a line that is neither a comment nor a sample.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <map>
#include <sstream>
#include <string>

namespace craned::metrics::testing {

struct Exposition {
  std::map<std::string, double> samples;     ///< "craned_mode{mode=\"IDLE\"}" -> 1
  std::map<std::string, std::string> types;  ///< "craned_mode" -> "gauge"
  bool has(const std::string& series) const { return samples.count(series) > 0; }
  /// The value of `series`; NaN (and a test failure) when it is missing.
  double at(const std::string& series) const {
    const auto it = samples.find(series);
    if (it == samples.end()) {
      ADD_FAILURE() << "no sample " << series;
      return std::nan("");
    }
    return it->second;
  }
};

inline Exposition parse_exposition(const std::string& text) {
  Exposition e;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line.rfind("# TYPE ", 0) == 0) {
      std::istringstream t(line.substr(7));
      std::string name, type;
      t >> name >> type;
      e.types[name] = type;
      continue;
    }
    if (line[0] == '#') continue;
    const std::size_t space = line.rfind(' ');
    if (space == std::string::npos || space == 0) {
      ADD_FAILURE() << "not a sample line: " << line;
      continue;
    }
    const std::string value = line.substr(space + 1);
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (end == value.c_str() || *end != '\0') {
      ADD_FAILURE() << "not a number in: " << line;
      continue;
    }
    e.samples[line.substr(0, space)] = v;
  }
  return e;
}

}  // namespace craned::metrics::testing
