#pragma once
// Counts heap allocations made by the calling thread while a scope is armed. The test binary that
// links alloc_counter.cpp replaces the global operator new and malloc itself (which Eigen calls
// directly), so nothing that allocates can slip past.
//
// Not in sanitizer builds: ASan and TSan own malloc, operator new and the pthread mutex functions,
// and replacing them beside their interceptors crashes (ASan: "CHECK failed: asan_posix.cpp:124
// ((tsd_key_inited)) != (0)") or hides what they check. There nothing is replaced, the counters
// stay at zero and the tests that rely on them skip: AKFILC_SKIP_WITHOUT_ALLOCATION_COUNTER().

#include <cstddef>

#include "sanitizer.hpp"

namespace akfilc::test {

/// True where the counters count (every build but a sanitizer build).
inline constexpr bool kCountingAvailable = !kSanitized;

class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  /// Allocations by this thread since construction.
  std::size_t count() const;
};

/// Counting on another thread (e.g. the daemon's loop thread, from its test hooks): arm and
/// disarm that thread; allocations and pthread mutex locks it makes while armed add up in
/// process-wide counters, read from any thread.
void arm_this_thread() noexcept;
void disarm_this_thread() noexcept;
void reset_thread_counts() noexcept;
std::size_t thread_allocations() noexcept;
std::size_t thread_mutex_locks() noexcept;

}  // namespace akfilc::test

/// First statement of a test that needs the counters: skips it, saying why, in a sanitizer build.
#define AKFILC_SKIP_WITHOUT_ALLOCATION_COUNTER()                                                  \
  do {                                                                                            \
    if (!::akfilc::test::kCountingAvailable)                                                      \
      GTEST_SKIP() << "sanitizer build: the sanitizer owns malloc, operator new and the pthread " \
                      "mutex functions, so allocations and locks are not counted";                \
  } while (0)
