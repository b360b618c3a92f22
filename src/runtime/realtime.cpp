#include <cerrno>
#include <cstring>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <akfilc/runtime/realtime.hpp>

namespace akfilc::runtime {

namespace {
// Touch the stack once so its pages are resident (and, after mlockall, locked) before the loop.
__attribute__((noinline)) void prefault_stack(std::size_t bytes) noexcept {
  volatile unsigned char* buf = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) buf[i] = 0;
}
}  // namespace

RealtimeResult apply_realtime(const RealtimeRequest& r, std::size_t stack_bytes) noexcept {
  RealtimeResult out;
  if (r.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      out.memory_locked = true;
      // Freed memory stays in the process and large blocks come from the heap, not mmap: after
      // the first trial the learner's matrices reuse locked, resident pages instead of having
      // the kernel map, zero and lock new ones each trial, work that is not preemptible
      // throughout and delays SCHED_FIFO wake-ups on that CPU.
      mallopt(M_TRIM_THRESHOLD, -1);
      mallopt(M_MMAP_MAX, 0);
    } else {
      out.mlock_errno = errno;
    }
  }
  if (r.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(r.cpu, &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    out.pinned = rc == 0;
    out.affinity_errno = rc;
  }
  if (r.priority > 0) {
    sched_param p{};
    p.sched_priority = r.priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    out.fifo = rc == 0;
    out.fifo_errno = rc;
  }
  prefault_stack(stack_bytes);
  return out;
}

bool keep_off_cpu(int cpu) noexcept {
  if (cpu < 0 || cpu >= CPU_SETSIZE) return false;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof(set), &set) != 0) return false;
  CPU_CLR(cpu, &set);
  if (CPU_COUNT(&set) == 0) return false;
  return pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
}

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  const timespec t = from_ns(deadline_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) == EINTR) {
  }
}

}  // namespace akfilc::runtime
