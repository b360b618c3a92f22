#include "log.hpp"

#include <cstring>
#include <iomanip>
#include <sstream>

#include <spdlog/async.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>

#include <akfilc/learning/learning_bandwidth.hpp>
#include <akfilc/service/journal.hpp>

namespace akfilc::apps::akfilcd {

namespace {

// `%J`: the line's syslog priority for journald's stream protocol (sd-daemon(3): SD_ERR "<3>",
// SD_WARNING "<4>", SD_INFO "<6>", SD_DEBUG "<7>"), so that `journalctl -p warning` finds faults.
class JournalPriority final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm& /*tm*/,
              spdlog::memory_buf_t& dest) override {
    const char* p = priority(msg.level);
    dest.append(p, p + 3);
  }
  std::unique_ptr<spdlog::custom_flag_formatter> clone() const override {
    return std::make_unique<JournalPriority>();
  }

 private:
  static const char* priority(spdlog::level::level_enum l) {
    switch (l) {
      case spdlog::level::critical:
        return "<2>";
      case spdlog::level::err:
        return "<3>";
      case spdlog::level::warn:
        return "<4>";
      case spdlog::level::info:
        return "<6>";
      default:
        return "<7>";
    }
  }
};

}  // namespace

std::shared_ptr<spdlog::logger> make_logger(const std::string& level) {
  spdlog::init_thread_pool(8192, 1);
  auto sink = std::make_shared<spdlog::sinks::stderr_sink_mt>();
  auto log = std::make_shared<spdlog::async_logger>("akf-ilcd", sink, spdlog::thread_pool(),
                                                    spdlog::async_overflow_policy::overrun_oldest);
  // journald stamps each line itself and takes its priority from the prefix; on a terminal (or
  // a file) the time is worth having.
  if (service::stderr_is_journal()) {
    auto f = std::make_unique<spdlog::pattern_formatter>();
    f->add_flag<JournalPriority>('J').set_pattern("%J%l: %v");
    log->set_formatter(std::move(f));
  } else {
    log->set_pattern("%H:%M:%S.%e %l: %v");
  }
  log->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(log);
  return log;
}

void log_start(const daemon::DaemonConfig& cfg, const std::string& path, const char* version) {
  spdlog::info("akf-ilcd {} on {}: {} axes, N = {}, {} Hz, config {}", version, cfg.machine_id,
               cfg.axes.size(), cfg.trial.samples, 1.0 / cfg.trial.period, path);
  // The law's speed per axis (docs/configuration.md, "Tuning the learning speed").
  const Weights& w = cfg.learning.weights;
  const double Ts = cfg.trial.period;
  for (const auto& a : cfg.axes) {
    if (w.bandwidth_hz > 0.0) {
      spdlog::info("axis {}: q = {}, rho = {:.3g} from learning.bandwidth_hz = {} Hz", a.name, w.q,
                   bandwidth_rho(a.nominal, w.q, w.bandwidth_hz, Ts), w.bandwidth_hz);
    } else {
      spdlog::info("axis {}: q = {}, rho = {:.3g}: learning bandwidth {:.1f} Hz", a.name, w.q,
                   w.rho, equivalent_bandwidth(a.nominal, w.q, w.rho, Ts));
    }
  }
  const daemon::GainLifetime life = daemon::simulated_gain_lifetime(cfg);
  if (cfg.trial.trials == 0 && life.trial >= 0) {
    spdlog::warn(
        "simulated axis {}'s gain wears to zero at trial {}: a run until stopped faults there "
        "(learning diverged); a scenario without wear runs on",
        life.axis, life.trial);
  }
}

std::string fmt_mae(const daemon::TrialReport& r, const daemon::DaemonConfig& c) {
  std::ostringstream s;
  for (std::size_t j = 0; j < r.mae.size(); ++j) {
    s << "  " << c.axes[j].name << " " << std::scientific << std::setprecision(2) << r.mae[j];
  }
  return s.str();
}

namespace {

void log_fault(const daemon::Event& e, const daemon::DaemonConfig& c) {
  const std::string axis = e.axis >= 0 && static_cast<std::size_t>(e.axis) < c.axes.size()
                               ? " on axis " + c.axes[static_cast<std::size_t>(e.axis)].name
                               : "";
  if (e.reason == daemon::FaultReason::emcy) {
    spdlog::error(
        "FAULT in trial {}: {}{} (error code 0x{:04X}); drives quick-stopped and disabled", e.trial,
        daemon::to_string(e.reason), axis, e.code);
  } else if (e.reason == daemon::FaultReason::heartbeat_lost) {
    spdlog::error(
        "FAULT in trial {}: {}{} (none for {:.3f} s, timeout {} s); drives quick-stopped and "
        "disabled",
        e.trial, daemon::to_string(e.reason), axis, e.value, c.bus.heartbeat_timeout);
  } else if (e.reason == daemon::FaultReason::commissioning) {
    spdlog::error("FAULT at bring-up: {}{}: {}; nothing moved, drives disabled",
                  daemon::to_string(e.reason), axis, drive::describe(e.sdo));
  } else if (e.reason == daemon::FaultReason::homing_error) {
    spdlog::error(
        "FAULT before trial {}: {}{} (statusword 0x{:04X}: bit 13 in homing mode); drives "
        "quick-stopped and disabled",
        e.trial, daemon::to_string(e.reason), axis, e.code);
  } else if (e.reason == daemon::FaultReason::homing_timeout ||
             e.reason == daemon::FaultReason::homing_mode) {
    std::string why;
    if (e.reason == daemon::FaultReason::homing_timeout && e.axis >= 0)
      why = fmt::format("not attained within {} s (axes[].homing.timeout)",
                        c.axes[static_cast<std::size_t>(e.axis)].homing.timeout);
    if (e.sdo.kind != drive::SdoFailure::Kind::none)
      why += (why.empty() ? "" : "; ") + drive::describe(e.sdo);
    spdlog::error("FAULT before trial {}: {}{}: {}; drives quick-stopped and disabled", e.trial,
                  daemon::to_string(e.reason), axis, why);
  } else if (e.reason == daemon::FaultReason::following_error) {
    spdlog::error("FAULT in trial {}: {}{} ({:.4f} m); drives quick-stopped and disabled", e.trial,
                  daemon::to_string(e.reason), axis, e.value);
  } else {
    spdlog::error("FAULT in trial {}: {}{}; drives quick-stopped and disabled", e.trial,
                  daemon::to_string(e.reason), axis);
  }
}

void log_realtime(const daemon::Event& e, const daemon::DaemonConfig& c) {
  if (e.rt.fifo) {
    spdlog::info("loop thread: SCHED_FIFO priority {}", c.realtime.priority);
  } else if (c.realtime.priority > 0) {
    spdlog::warn(
        "loop thread: SCHED_FIFO priority {} REFUSED ({}): it runs as an ordinary thread and "
        "its "
        "timing is not guaranteed (grant CAP_SYS_NICE or LimitRTPRIO)",
        c.realtime.priority, std::strerror(e.rt.fifo_errno));
  }
  if (c.realtime.lock_memory && !e.rt.memory_locked) {
    spdlog::warn("mlockall refused ({}): memory may be paged out", std::strerror(e.rt.mlock_errno));
  }
  if (c.realtime.cpu >= 0 && !e.rt.pinned) {
    spdlog::warn("CPU affinity {} refused ({})", c.realtime.cpu,
                 std::strerror(e.rt.affinity_errno));
  }
}

}  // namespace

void log_event(const daemon::Event& e, const daemon::DaemonConfig& c) {
  using T = daemon::Event::Type;
  switch (e.type) {
    case T::state:
      // Every trial passes Homing, Running and Learning: those are debug detail; the rest is news.
      if (e.state == daemon::Lifecycle::homing || e.state == daemon::Lifecycle::running ||
          e.state == daemon::Lifecycle::learning) {
        spdlog::debug("state {} (trial {})", daemon::to_string(e.state), e.trial);
      } else {
        spdlog::info("state {} (trial {})", daemon::to_string(e.state), e.trial);
      }
      break;
    case T::fault:
      log_fault(e, c);
      break;
    case T::realtime:
      log_realtime(e, c);
      break;
    case T::learning_late:
      spdlog::warn("learning is late for trial {}: the axes wait at home", e.trial);
      break;
    case T::trial_rejected:
      spdlog::warn("trial {} had too many missing or rejected samples: not learned from", e.trial);
      break;
    case T::learning_reset:
      spdlog::warn("learning reset: nominal models, trial 0; waiting for a start command");
      break;
    case T::fault_cleared:
      spdlog::warn(
          "fault reset by command ({}): bringing the drives up again; trial {} runs again "
          "from its start",
          daemon::to_string(e.reason), e.trial);
      break;
  }
}

}  // namespace akfilc::apps::akfilcd
