#pragma once
// Real-time set-up of the calling thread and an absolute-time periodic clock
// (LinuxCNC / IgH EtherCAT style: clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) on a schedule
// that never drifts, SCHED_FIFO, mlockall, a pre-faulted stack).

#include <cstdint>
#include <time.h>

namespace akfilc::runtime {

struct RealtimeRequest {
  int priority = 80;  ///< SCHED_FIFO priority; 0: leave the scheduling policy alone
  int cpu = -1;       ///< pin to this CPU; -1: any
  bool lock_memory = true;
};

/// What was granted; errno values of what was refused (0: granted or not asked).
struct RealtimeResult {
  bool fifo = false;
  int fifo_errno = 0;
  bool memory_locked = false;
  int mlock_errno = 0;
  bool pinned = false;
  int affinity_errno = 0;
};

/// Keeps the calling thread, and every thread it starts from now on, off `cpu`: the loop's CPU
/// then runs the loop (which pins itself there) and what follows it, not the daemon's other work,
/// whose system calls a kernel without full preemption finishes before the loop can wake.
/// False (and nothing changed) for cpu < 0 or where no other CPU is allowed.
bool keep_off_cpu(int cpu) noexcept;

/// Applies the request to the calling thread (and mlockall to the process), and touches
/// `stack_bytes` of stack so that the loop never page-faults on it. Never fails: what is refused
/// is reported, and the thread runs as an ordinary one.
RealtimeResult apply_realtime(const RealtimeRequest& request,
                              std::size_t stack_bytes = 256UL * 1024UL) noexcept;

inline std::int64_t to_ns(const timespec& t) noexcept {
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000LL + t.tv_nsec;
}
inline timespec from_ns(std::int64_t ns) noexcept {
  return timespec{static_cast<time_t>(ns / 1000000000LL), static_cast<long>(ns % 1000000000LL)};
}
inline std::int64_t monotonic_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return to_ns(t);
}
/// Wall-clock time (CLOCK_REALTIME): for stamps compared across processes (status latency).
inline std::int64_t realtime_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return to_ns(t);
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns` (EINTR is retried).
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

}  // namespace akfilc::runtime
