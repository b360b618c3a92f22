#include "alloc_counter.hpp"

#include <cstdlib>
#include <new>

namespace {
thread_local bool armed = false;
thread_local std::size_t allocations = 0;
inline void note() {
  if (armed) ++allocations;
}
}  // namespace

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

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define AKFILC_COUNT_MALLOC 0
#else
#define AKFILC_COUNT_MALLOC 1
#endif

bool akfilc::test::counts_malloc() {
  return AKFILC_COUNT_MALLOC != 0;
}

#if AKFILC_COUNT_MALLOC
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
#endif

// operator new: counted itself (so that the count holds under sanitizers too), then malloc.
namespace {
void* counted_new(std::size_t n) {
#if !AKFILC_COUNT_MALLOC
  note();
#endif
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
