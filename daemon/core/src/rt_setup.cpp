#include "craned/daemon/rt_setup.hpp"

#include <malloc.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace craned::daemon {
namespace {

std::string error_text(int err) {
  return std::strerror(err);
}

void append(std::string& warning, const std::string& text) {
  if (!warning.empty()) warning += "; ";
  warning += text;
}

}  // namespace

MemoryLockResult lock_memory(std::size_t heap_prefault_bytes) {
  MemoryLockResult r;
  // Keep freed memory in the process and serve every malloc from the heap
  // (mmap'ed chunks would be unmapped and faulted in again).
  if (mallopt(M_TRIM_THRESHOLD, -1) != 1) append(r.warning, "mallopt(M_TRIM_THRESHOLD) failed");
  if (mallopt(M_MMAP_MAX, 0) != 1) append(r.warning, "mallopt(M_MMAP_MAX) failed");
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.locked = true;
  } else {
    append(r.warning, "mlockall: " + error_text(errno) +
                          " (raise LimitMEMLOCK / RLIMIT_MEMLOCK or run with CAP_IPC_LOCK)");
  }
  if (heap_prefault_bytes > 0) {
    auto* block = static_cast<volatile char*>(std::malloc(heap_prefault_bytes));
    if (block != nullptr) {
      const long page = sysconf(_SC_PAGESIZE);
      for (std::size_t i = 0; i < heap_prefault_bytes; i += static_cast<std::size_t>(page)) {
        block[i] = 0;
      }
      std::free(const_cast<char*>(block));
    }
  }
  return r;
}

void prefault_stack(std::size_t bytes) {
  // One page-sized buffer per call, recursing until `bytes` are touched
  // (volatile keeps the compiler from dropping the writes or the frames).
  constexpr std::size_t kChunk = 4096;
  volatile char chunk[kChunk];
  for (std::size_t i = 0; i < kChunk; i += 64) chunk[i] = static_cast<char>(i);
  if (bytes > kChunk) prefault_stack(bytes - kChunk);
  static_cast<void>(chunk[0]);
}

SchedulingInfo current_scheduling() {
  SchedulingInfo info;
  sched_param param{};
  pthread_getschedparam(pthread_self(), &info.policy, &param);
  info.priority = param.sched_priority;
  return info;
}

RtThread::~RtThread() {
  if (running_) join();
}

void* RtThread::trampoline(void* self) {
  static_cast<RtThread*>(self)->body_();
  return nullptr;
}

RtThreadResult RtThread::start(const RtThreadOptions& options, std::function<void()> body) {
  body_ = std::move(body);
  const bool want_fifo = options.priority > 0;
  const bool want_pin = options.cpu >= 0;

  // Everything requested first; then without pinning, without SCHED_FIFO,
  // without both. What the successful attempt dropped becomes the warning.
  struct Attempt {
    bool fifo;
    bool pin;
  };
  const Attempt attempts[] = {
      {want_fifo, want_pin}, {want_fifo, false}, {false, want_pin}, {false, false}};
  int last_error = 0;
  for (const Attempt& a : attempts) {
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, options.stack_bytes);
    if (a.fifo) {
      sched_param param{};
      param.sched_priority = options.priority;
      pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
      pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
      pthread_attr_setschedparam(&attr, &param);
    }
    if (a.pin) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(options.cpu, &set);
      pthread_attr_setaffinity_np(&attr, sizeof set, &set);
    }
    last_error = pthread_create(&thread_, &attr, &RtThread::trampoline, this);
    pthread_attr_destroy(&attr);
    if (last_error != 0) continue;

    RtThreadResult r;
    running_ = true;
    r.started = true;
    r.fifo = a.fifo;
    r.pinned = a.pin;
    if (want_fifo && !a.fifo) {
      append(r.warning, "SCHED_FIFO priority " + std::to_string(options.priority) +
                            " not permitted (needs CAP_SYS_NICE or RLIMIT_RTPRIO): the control "
                            "loop runs WITHOUT real-time priority");
    }
    if (want_pin && !a.pin) {
      append(r.warning, "CPU affinity to CPU " + std::to_string(options.cpu) + " not applied");
    }
    return r;
  }
  RtThreadResult r;
  r.warning = "pthread_create: " + error_text(last_error);
  return r;
}

void RtThread::join() {
  if (!running_) return;
  pthread_join(thread_, nullptr);
  running_ = false;
}

}  // namespace craned::daemon
