#include "samples.hpp"

#include <akfilc/runtime/realtime.hpp>

namespace akfilc::ops::samples {

akfilc_dds_Lifecycle to_dds(daemon::Lifecycle s) noexcept {
  switch (s) {
    case daemon::Lifecycle::init:
      return akfilc_dds_INIT;
    case daemon::Lifecycle::connecting:
      return akfilc_dds_CONNECTING;
    case daemon::Lifecycle::idle:
      return akfilc_dds_IDLE;
    case daemon::Lifecycle::homing:
      return akfilc_dds_HOMING;
    case daemon::Lifecycle::running:
      return akfilc_dds_RUNNING;
    case daemon::Lifecycle::learning:
      return akfilc_dds_LEARNING;
    case daemon::Lifecycle::finished:
      return akfilc_dds_FINISHED;
    case daemon::Lifecycle::fault:
      return akfilc_dds_FAULT;
    case daemon::Lifecycle::stopped:
      return akfilc_dds_STOPPED;
    case daemon::Lifecycle::paused:
      return akfilc_dds_PAUSED;
  }
  return akfilc_dds_INIT;
}

void StatsCopy::take(const runtime::LoopStats& s) {
  s.wakeup.copy_to(wakeup);
  s.exec.copy_to(exec);
  cycles = s.cycles.load(std::memory_order_relaxed);
  overruns = s.overruns.load(std::memory_order_relaxed);
  missing = s.missing_feedback.load(std::memory_order_relaxed);
  rejected = s.rejected_samples.load(std::memory_order_relaxed);
  saturations = s.saturations.load(std::memory_order_relaxed);
  exec_sum_ns = s.exec_sum_ns.load(std::memory_order_relaxed);
  exec_max_ns = s.exec_max_ns.load(std::memory_order_relaxed);
  wakeup_max_ns = s.wakeup.max_ns();
}

akfilc_dds_LoopWindow window(const StatsCopy& now, const StatsCopy* before) {
  akfilc_dds_LoopWindow w{};
  Bins wake = now.wakeup;
  Bins exec = now.exec;
  StatsCopy zero;
  const StatsCopy& b = before != nullptr ? *before : zero;
  for (std::size_t i = 0; i < wake.size(); ++i) {
    wake[i] -= std::min(wake[i], b.wakeup[i]);
    exec[i] -= std::min(exec[i], b.exec[i]);
  }
  w.wakeup_p50_us = runtime::LatencyHistogram::quantile_us(wake, 0.5);
  w.wakeup_p99_us = runtime::LatencyHistogram::quantile_us(wake, 0.99);
  w.cycles = now.cycles - b.cycles;
  w.overruns = now.overruns - b.overruns;
  w.missing_feedback = now.missing - b.missing;
  w.rejected_samples = now.rejected - b.rejected;
  w.saturations = now.saturations - b.saturations;
  w.exec_avg_us = w.cycles > 0 ? static_cast<double>(now.exec_sum_ns - b.exec_sum_ns) /
                                     static_cast<double>(w.cycles) / 1e3
                               : 0.0;
  if (before == nullptr) {
    // Since start the exact maxima are known.
    w.wakeup_max_us = static_cast<double>(now.wakeup_max_ns) / 1e3;
    w.exec_max_us = static_cast<double>(now.exec_max_ns) / 1e3;
  } else {
    // For a window only the histogram's bin edge (1 us resolution below 1 ms).
    w.wakeup_max_us = runtime::LatencyHistogram::max_us(wake);
    w.exec_max_us = runtime::LatencyHistogram::max_us(exec);
  }
  return w;
}

IncomingCommand incoming(const akfilc_dds_Command& c, dds_instance_handle_t writer) {
  IncomingCommand in;
  in.machine_id = c.machine_id;
  in.request_id = c.request_id;
  in.sender = c.sender;
  in.trials = c.trials;
  in.writer = writer;
  switch (c.kind) {
    case akfilc_dds_START:
      in.kind = CommandKind::start;
      break;
    case akfilc_dds_PAUSE:
      in.kind = CommandKind::pause;
      break;
    case akfilc_dds_RESUME:
      in.kind = CommandKind::resume;
      break;
    case akfilc_dds_STOP:
      in.kind = CommandKind::stop;
      break;
    case akfilc_dds_RESET_LEARNING:
      in.kind = CommandKind::reset_learning;
      break;
    case akfilc_dds_RESET_FAULT:
      in.kind = CommandKind::reset_fault;
      break;
  }
  return in;
}

}  // namespace akfilc::ops::samples
