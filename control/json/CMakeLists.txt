# craned_json: JSON through nlohmann-json (Debian's nlohmann-json3-dev) for
# everything off the real-time path: the tools' results, the run summaries,
# the JSON of the DDS samples and the simulators' event lines. One form for
# numbers (the shortest text that reads back to the same double), for
# non-finite values (null) and for strings (always escaped). See
# DEVELOPERS.md, "JSON".
find_package(nlohmann_json 3.10 REQUIRED)
add_library(craned_json src/json.cpp)
target_include_directories(craned_json PUBLIC include)
target_link_libraries(craned_json PUBLIC nlohmann_json::nlohmann_json)
