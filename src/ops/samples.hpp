#pragma once
// What ops::StatusService puts into and takes out of the generated DDS types: the lifecycle enum,
// windows of the loop's statistics, sequences, and a command sample as the gate sees it.

#include <algorithm>
#include <cstring>

#include <akfilc/daemon/controller.hpp>
#include <akfilc/dds/domain.hpp>
#include <akfilc/ops/command_gate.hpp>
#include <akfilc/runtime/loop_stats.hpp>

namespace akfilc::ops::samples {

using Bins = runtime::LatencyHistogram::Bins;

akfilc_dds_Lifecycle to_dds(daemon::Lifecycle s) noexcept;

/// A copy of the loop's statistics, to take windows between two copies.
struct StatsCopy {
  Bins wakeup{};
  Bins exec{};
  std::uint64_t cycles = 0, overruns = 0, missing = 0, rejected = 0, saturations = 0;
  std::int64_t exec_sum_ns = 0;
  std::int64_t exec_max_ns = 0;
  std::int64_t wakeup_max_ns = 0;

  void take(const runtime::LoopStats& s);
};

/// What changed between `before` and `now`; since start when `before` is null.
akfilc_dds_LoopWindow window(const StatsCopy& now, const StatsCopy* before);

/// Sequences of the generated C types: set from a std::vector or Eigen vector, owned by the sample.
template <typename Seq>
inline void set_seq(Seq& seq, const double* data, std::size_t n, bool bounded_16) {
  if (bounded_16) n = std::min<std::size_t>(n, 16);
  seq._maximum = static_cast<std::uint32_t>(n);
  seq._length = static_cast<std::uint32_t>(n);
  seq._buffer = static_cast<double*>(dds_alloc(sizeof(double) * std::max<std::size_t>(n, 1)));
  if (n > 0) std::memcpy(seq._buffer, data, sizeof(double) * n);
  seq._release = true;
}

/// The sample's fields for the gate; a kind beyond the IDL's stays empty.
IncomingCommand incoming(const akfilc_dds_Command& c, dds_instance_handle_t writer);

}  // namespace akfilc::ops::samples
