#include "alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <dlfcn.h>
#include <new>
#include <pthread.h>

namespace {
thread_local bool armed = false;
thread_local std::size_t allocations = 0;
thread_local bool thread_armed = false;
std::atomic<std::size_t> g_thread_allocations{0};
std::atomic<std::size_t> g_thread_locks{0};
inline void note() {
  if (armed) ++allocations;
  if (thread_armed) g_thread_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

void akfilc::test::arm_this_thread() noexcept {
  thread_armed = true;
}
void akfilc::test::disarm_this_thread() noexcept {
  thread_armed = false;
}
void akfilc::test::reset_thread_counts() noexcept {
  g_thread_allocations = 0;
  g_thread_locks = 0;
}
std::size_t akfilc::test::thread_allocations() noexcept {
  return g_thread_allocations.load();
}
std::size_t akfilc::test::thread_mutex_locks() noexcept {
  return g_thread_locks.load();
}

#if !AKFILC_TEST_SANITIZED
// pthread mutexes (std::mutex, spdlog, stdio locks all end here): counted on an armed thread.
// The originals come from dlsym(RTLD_NEXT); libc's own internal locking does not go through these
// public symbols, so resolving them cannot recurse.
namespace {
using LockFn = int (*)(pthread_mutex_t*);
LockFn real(const char* name) {
  return reinterpret_cast<LockFn>(dlsym(RTLD_NEXT, name));
}
}  // namespace
extern "C" {
int pthread_mutex_lock(pthread_mutex_t* m) {
  static const LockFn original = real("pthread_mutex_lock");
  if (thread_armed) g_thread_locks.fetch_add(1, std::memory_order_relaxed);
  return original(m);
}
int pthread_mutex_trylock(pthread_mutex_t* m) {
  static const LockFn original = real("pthread_mutex_trylock");
  if (thread_armed) g_thread_locks.fetch_add(1, std::memory_order_relaxed);
  return original(m);
}
}
#endif

namespace akfilc::test {
AllocationCounter::AllocationCounter() {
  allocations = 0;
  armed = true;
}
AllocationCounter::~AllocationCounter() {
  armed = false;
}
std::size_t AllocationCounter::count() const {
  return allocations;
}
}  // namespace akfilc::test

#if AKFILC_TEST_SANITIZED
// Sanitizer build: nothing is replaced (see alloc_counter.hpp), the counters stay at zero.
#else
// glibc lets an executable interpose malloc; the originals stay reachable as __libc_*.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  note();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  note();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  note();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;
}
}

// operator new goes to the malloc above (counted there).
namespace {
void* counted_new(std::size_t n) {
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t n) {
  return counted_new(n);
}
void* operator new[](std::size_t n) {
  return counted_new(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
#endif
