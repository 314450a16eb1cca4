# craned_rt: header-only real-time primitives (SpscQueue, History, fixed-size
# text). Every call is allocation-free, lock-free and noexcept where it can
# be, so it may run inside the real-time cycle. Depends on nothing.
add_library(craned_rt INTERFACE)
target_include_directories(craned_rt INTERFACE include)
