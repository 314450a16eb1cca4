// Counts heap allocations made by this thread while a scope is armed, by
// replacing the global operator new family and malloc/calloc/realloc in the
// test executable. Link `craned_alloc_counter` into a test that asserts the
// real-time cycle allocates nothing. Not available in sanitizer builds
// (the sanitizers own the allocator there); such tests are built only when
// CRANED_SANITIZE is off.
#pragma once

#include <cstddef>

namespace craned::testing {

/// Allocations counted so far on this thread while armed.
std::size_t allocation_count();

/// While alive, allocations on this thread are counted.
class AllocationScope {
 public:
  AllocationScope();
  ~AllocationScope();
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  /// Allocations since this scope was opened.
  std::size_t count() const;

 private:
  std::size_t start_;
};

}  // namespace craned::testing
