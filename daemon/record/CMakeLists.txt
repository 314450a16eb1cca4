# craned_mcap: the MCAP writer and reader (mcap.hpp), the JSON writer and
# schemas of the recorded channels, and the recorder thread that takes the
# real-time cycle's records through SPSC queues into rotating MCAP files.
# See include/craned/record/*.hpp and docs/replay.md.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

add_library(craned_mcap
  src/records.cpp
  src/writer.cpp
  src/reader.cpp
  src/json_writer.cpp
  src/schema.cpp
  src/recorder.cpp
  src/attachment.cpp)
target_include_directories(craned_mcap PUBLIC include)
target_compile_definitions(craned_mcap PRIVATE CRANED_VERSION="${PROJECT_VERSION}")
target_link_libraries(craned_mcap PRIVATE PkgConfig::ZSTD PUBLIC craned_rt Threads::Threads)
