// Real-time process set-up, done once before the control loop starts:
//
//   lock_memory()      mlockall(MCL_CURRENT | MCL_FUTURE), no heap trimming,
//                      no mmap'ed mallocs, and the heap prefaulted, so the
//                      cycle never takes a page fault;
//   RtThread::start()  the control thread, created with an explicit
//                      SCHED_FIFO attribute and CPU affinity (the only
//                      real-time thread of the process). When the process
//                      may not do that (no CAP_SYS_NICE / RLIMIT_RTPRIO), the
//                      thread runs at normal priority and the result says
//                      why, for the caller to log as a warning from the
//                      non-real-time side;
//   prefault_stack()   called first thing on the control thread.
//
// Threads: lock_memory() and RtThread::start()/join() on the main thread.
#pragma once

#include <pthread.h>

#include <cstddef>
#include <functional>
#include <string>

namespace craned::daemon {

struct MemoryLockResult {
  bool locked = false;  ///< mlockall succeeded
  std::string warning;  ///< empty when everything succeeded
};

/// mlockall + mallopt(M_TRIM_THRESHOLD, -1) + mallopt(M_MMAP_MAX, 0), then
/// touches `heap_prefault_bytes` of heap and gives it back to malloc (which
/// keeps it, as trimming is off).
MemoryLockResult lock_memory(std::size_t heap_prefault_bytes);

/// Touches `bytes` of the calling thread's stack.
void prefault_stack(std::size_t bytes);

struct RtThreadOptions {
  int priority = 80;  ///< SCHED_FIFO priority, 1..99; 0 = normal scheduling
  int cpu = -1;       ///< CPU to pin to; -1 = any
  std::size_t stack_bytes = 1 << 20;
};

struct RtThreadResult {
  bool started = false;
  bool fifo = false;    ///< runs SCHED_FIFO at the requested priority
  bool pinned = false;  ///< CPU affinity applied
  std::string warning;  ///< why it is not real-time / not pinned (empty: all applied)
};

/// The control thread. Not copyable; join() before destruction.
class RtThread {
 public:
  RtThread() = default;
  RtThread(const RtThread&) = delete;
  RtThread& operator=(const RtThread&) = delete;
  ~RtThread();

  /// Starts `body` with SCHED_FIFO and the affinity of `options`; falls back
  /// to normal scheduling (and/or no pinning) when not permitted.
  RtThreadResult start(const RtThreadOptions& options, std::function<void()> body);
  void join();
  bool joinable() const { return running_; }

 private:
  static void* trampoline(void* self);
  std::function<void()> body_;
  pthread_t thread_{};
  bool running_ = false;
};

/// The calling thread's scheduling policy (SCHED_OTHER, SCHED_FIFO, ...) and priority.
struct SchedulingInfo {
  int policy = 0;
  int priority = 0;
};
SchedulingInfo current_scheduling();

}  // namespace craned::daemon
