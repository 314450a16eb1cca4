// The fault matrix of docs/safety.md is produced by the tests that show each
// row: record_fault_row() writes the row (fault, detection, reaction, final
// state, test) to $CRANED_FAULT_MATRIX_DIR (nothing when it is not set), one file per
// fault, only when the calling test has not failed so far; tools/fault-matrix
// makes the table from those files and `tools/fault-matrix --check` (a ctest)
// fails when docs/safety.md's table differs from it.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace craned::daemon {

inline void record_fault_row(const std::string& fault, const std::string& detection,
                             const std::string& reaction, const std::string& final_state,
                             const std::string& test) {
  const char* env = std::getenv("CRANED_FAULT_MATRIX_DIR");  // tools/fault-matrix sets it
#ifdef CRANED_FAULT_MATRIX_DIR
  const char* dir_name = env != nullptr ? env : CRANED_FAULT_MATRIX_DIR;
#else
  const char* dir_name = env;
#endif
  if (dir_name == nullptr) return;
  {
    namespace fs = std::filesystem;
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the fault: one file per row
    for (const char c : fault) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
    const fs::path dir = dir_name;
    fs::create_directories(dir);
    const fs::path file = dir / (std::to_string(h) + ".tsv");
    if (::testing::Test::HasFailure()) {
      fs::remove(file);  // a failed test shows nothing
      return;
    }
    std::ofstream(file) << fault << '\t' << detection << '\t' << reaction << '\t' << final_state
                        << '\t' << test << '\n';
  }
}

}  // namespace craned::daemon
