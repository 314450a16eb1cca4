// JSON for everything off the real-time path, through nlohmann-json
// (nlohmann::ordered_json: keys stay in the order they were added).
//
//   craned::json::Json j;
//   j["stop_position_m"] = craned::json::number(x);   // null when x is NaN or infinite
//   j["controller"] = name;                             // escaped, whatever it contains
//   std::puts(craned::json::dump(j).c_str());           // {"stop_position_m": 0.97, ...}
//
// The one form, documented in DEVELOPERS.md ("JSON"):
//   * numbers: the shortest text that reads back to the same double (a
//     double always has a '.' or an exponent: 10.0, 1e-07); integers as
//     integers;
//   * NaN and +-infinity: null (never `nan`, which is not JSON);
//   * strings: escaped (quotes, backslashes, control characters); bytes that
//     are not valid UTF-8 are replaced by U+FFFD instead of throwing.
// dump() writes one line with ", " and ": " (results and summaries);
// dump_compact() one line without spaces (streams of one object per line).
//
// Threads: any, but never the real-time cycle (allocates).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace craned::json {

using Json = nlohmann::ordered_json;

/// `v` when finite, else null.
Json number(double v);

/// `{"key": value, "key": [1, 2]}` on one line.
std::string dump(const Json& j);
/// `{"key":value,"key":[1,2]}` on one line.
std::string dump_compact(const Json& j);

}  // namespace craned::json
