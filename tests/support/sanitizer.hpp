#pragma once
// Whether this translation unit is built with a sanitizer, and how much slower that makes it, for
// tests that must skip something meaningless under it or widen a timing bound. tools/sanitize
// builds with -DAKFILC_SANITIZE=..., which defines AKFILC_SANITIZED; the compilers' own macros
// catch the other sanitized builds (tools/fuzz's).

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define AKFILC_TEST_ASAN 1
#endif
#if __has_feature(thread_sanitizer)
#define AKFILC_TEST_TSAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) && !defined(AKFILC_TEST_ASAN)
#define AKFILC_TEST_ASAN 1
#endif
#if defined(__SANITIZE_THREAD__) && !defined(AKFILC_TEST_TSAN)
#define AKFILC_TEST_TSAN 1
#endif
#if defined(AKFILC_SANITIZED) || defined(AKFILC_TEST_ASAN) || defined(AKFILC_TEST_TSAN)
#define AKFILC_TEST_SANITIZED 1
#else
#define AKFILC_TEST_SANITIZED 0
#endif

namespace akfilc::test {

inline constexpr bool kSanitized = AKFILC_TEST_SANITIZED != 0;

/// Factor for the timing bounds of tests (periods, deadlines, waits for a state): 1 in a plain
/// build, 3 under a sanitizer. AddressSanitizer + UBSan make this code 2-3x slower; TSan makes
/// memory-heavy code 5-15x slower, but the daemon's loop does little per tick and keeps up.
inline constexpr double kTimingScale = AKFILC_TEST_SANITIZED ? 3.0 : 1.0;

}  // namespace akfilc::test
