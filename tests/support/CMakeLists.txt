# Test support. The allocation counter replaces the allocator, so it is left
# out of sanitizer builds (tests that need it are not built there).
if(NOT CRANED_SANITIZE)
  add_library(craned_alloc_counter STATIC alloc_counter.cpp)
  target_include_directories(craned_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
endif()
