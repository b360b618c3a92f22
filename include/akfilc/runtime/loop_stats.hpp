#pragma once
// Timing of the loop thread, measured and reported, not assumed: a wake-up latency histogram
// (how late clock_nanosleep returned against the schedule), execution time per tick, deadline
// overruns, feedback that did not arrive. Written only by the loop thread with relaxed atomics
// (no locks), read by anyone.

#include <array>
#include <atomic>
#include <cstdint>

namespace akfilc::runtime {

/// Latency in microseconds: 1 us bins to 1 ms, 10 us bins to 10 ms, 100 us bins to 100 ms,
/// then one overflow bin.
class LatencyHistogram {
 public:
  static constexpr std::size_t kBins = 1000 + 900 + 900 + 1;
  using Bins = std::array<std::uint64_t, kBins>;

  void add(std::int64_t ns) noexcept {
    bins_[bin(ns)].fetch_add(1, std::memory_order_relaxed);
    count_.fetch_add(1, std::memory_order_relaxed);
    std::int64_t m = max_ns_.load(std::memory_order_relaxed);
    while (ns > m && !max_ns_.compare_exchange_weak(m, ns, std::memory_order_relaxed)) {
    }
  }
  std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  std::int64_t max_ns() const noexcept { return max_ns_.load(std::memory_order_relaxed); }
  /// The upper edge of the bin holding quantile q (0..1), in microseconds.
  double quantile_us(double q) const noexcept {
    const std::uint64_t n = count();
    if (n == 0) return 0.0;
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(n - 1)) + 1;
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      seen += bins_[b].load(std::memory_order_relaxed);
      if (seen >= target) return upper_us(b);
    }
    return upper_us(kBins - 1);
  }
  /// A copy of the counts (relaxed reads: a sample added meanwhile may or may not be in it).
  void copy_to(Bins& out) const noexcept {
    for (std::size_t b = 0; b < kBins; ++b) out[b] = bins_[b].load(std::memory_order_relaxed);
  }
  /// Quantile q of counts such as the difference of two copies (a window of the loop's life).
  static double quantile_us(const Bins& bins, double q) noexcept {
    std::uint64_t n = 0;
    for (const auto c : bins) n += c;
    if (n == 0) return 0.0;
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(n - 1)) + 1;
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      seen += bins[b];
      if (seen >= target) return upper_us(b);
    }
    return upper_us(kBins - 1);
  }
  /// The upper edge of the highest non-empty bin of `bins` (0 when empty).
  static double max_us(const Bins& bins) noexcept {
    for (std::size_t b = kBins; b-- > 0;) {
      if (bins[b] != 0) return upper_us(b);
    }
    return 0.0;
  }
  void reset() noexcept {
    for (auto& b : bins_) b.store(0, std::memory_order_relaxed);
    count_.store(0, std::memory_order_relaxed);
    max_ns_.store(0, std::memory_order_relaxed);
  }

  /// The upper edge of bin b in microseconds (the overflow bin: 1e9).
  static double upper_us(std::size_t b) noexcept {
    if (b < 1000) return static_cast<double>(b + 1);
    if (b < 1900) return 1000.0 + 10.0 * static_cast<double>(b - 1000 + 1);
    if (b < 2800) return 10000.0 + 100.0 * static_cast<double>(b - 1900 + 1);
    return 1e9;
  }

 private:
  static std::size_t bin(std::int64_t ns) noexcept {
    const std::int64_t us = ns < 0 ? 0 : ns / 1000;
    if (us < 1000) return static_cast<std::size_t>(us);
    if (us < 10000) return 1000 + static_cast<std::size_t>((us - 1000) / 10);
    if (us < 100000) return 1900 + static_cast<std::size_t>((us - 10000) / 100);
    return kBins - 1;
  }
  std::array<std::atomic<std::uint64_t>, kBins> bins_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::int64_t> max_ns_{0};
};

struct LoopStats {
  LatencyHistogram wakeup;
  LatencyHistogram exec;  ///< execution time per tick (for windows; exec_max_ns is exact)
  std::atomic<std::uint64_t> cycles{0};
  std::atomic<std::uint64_t> overruns{0};          ///< ticks that ended after the next deadline
  std::atomic<std::uint64_t> missing_feedback{0};  ///< samples whose TPDO did not arrive in time
  std::atomic<std::uint64_t> rejected_samples{0};  ///< impossible positions, rejected
  std::atomic<std::uint64_t> saturations{0};       ///< commands clamped to u_max
  std::atomic<std::uint64_t> late_inputs{0};       ///< ticks spent at home waiting for learning
  std::atomic<std::uint64_t> rejected_frames{0};   ///< received frames that did not decode
  std::atomic<std::uint64_t> late_replies{0};      ///< TPDOs answering an earlier SYNC, discarded
  std::atomic<std::int64_t> exec_max_ns{0};
  std::atomic<std::int64_t> exec_sum_ns{0};
};

}  // namespace akfilc::runtime
