#pragma once
// Counts heap allocations made by the calling thread while a scope is armed. The test binary that
// links alloc_counter.cpp replaces the global operator new (and, outside sanitizer builds, malloc
// itself, which Eigen calls directly), so nothing that allocates can slip past.

#include <cstddef>

namespace akfilc::test {

class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  /// Allocations by this thread since construction.
  std::size_t count() const;
};

/// True when malloc itself is intercepted (not under ASan/TSan, which own malloc).
bool counts_malloc();

/// Counting on another thread (e.g. the daemon's loop thread, from its test hooks): arm and
/// disarm that thread; allocations and pthread mutex locks it makes while armed add up in
/// process-wide counters, read from any thread.
void arm_this_thread() noexcept;
void disarm_this_thread() noexcept;
void reset_thread_counts() noexcept;
std::size_t thread_allocations() noexcept;
std::size_t thread_mutex_locks() noexcept;

}  // namespace akfilc::test
