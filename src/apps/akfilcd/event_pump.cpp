#include "event_pump.hpp"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <utility>

#include <spdlog/spdlog.h>

#include "log.hpp"
#include "signals.hpp"
#include <akfilc/service/status.hpp>

namespace akfilc::apps::akfilcd {

namespace {

// How soon a trial report reaches the log and the monitors (DDS) after the learner.
constexpr timespec kPumpPeriod{0, 20000000};

[[noreturn]] void exit_now() {
  spdlog::error("second signal: exiting now");
  spdlog::shutdown();
  std::_Exit(1);
}

/// Takes a pending signal within `wait` (0: none); logs an ignored one and returns 0 for it.
int take_signal(const sigset_t& signals, const timespec& wait) {
  siginfo_t info{};
  const int sig = sigtimedwait(&signals, &info, &wait);
  if (signal_action(sig) == SignalAction::stop) return sig;
  if (signal_action(sig) == SignalAction::ignore)
    spdlog::info("{} (SIG{}, from pid {}): ignored, it means nothing to akf-ilcd", strsignal(sig),
                 sigabbrev_np(sig), info.si_pid);
  return 0;
}

}  // namespace

std::vector<daemon::TrialReport> EventPump::run() {
  while (!ctl_.done()) {
    wait_for_signal();
    if (dds_ != nullptr && dds_->stop_requested() && !stopping_) {
      spdlog::warn("stop command: stopping after this sample");
      stop();
    }
    drain();
    if (dds_ != nullptr) dds_->publish_if_plan_changed();
    notifier_.poll(ctl_.cycles());  // WATCHDOG=1 only if the loop advanced since the last one
    if (ctl_.state() == daemon::Lifecycle::fault && !stopping_ &&
        cfg_.trial.on_fault == daemon::TrialConfig::OnFault::exit) {
      // trial.on_fault: exit. A faulted daemon exits (status 3) with the drives disabled and
      // the learned state as persisted; systemd's Restart=on-failure then brings it back,
      // resuming from that state. (on_fault: wait stays for an operator's reset-fault.)
      stopping_ = true;
      ctl_.request_stop();
    }
  }
  notifier_.stopping();  // the run has ended (finished, fault or signal): the stop has begun
  join();
  drain();
  return std::move(reports_);
}

void EventPump::wait_for_signal() {
  const int sig = take_signal(signals_, kPumpPeriod);
  if (sig == 0) return;
  if (stopping_) exit_now();
  spdlog::warn("{}: stopping after this sample (a second signal exits at once)", strsignal(sig));
  stop();
}

void EventPump::stop() {
  stopping_ = true;
  ctl_.request_stop();
  notifier_.stopping();
}

void EventPump::join() {
  std::atomic<bool> joined{false};
  std::thread joiner([&] {
    ctl_.join();
    joined = true;
  });
  while (!joined) {
    const int sig = take_signal(signals_, kPumpPeriod);
    if (sig != 0 && stopping_) exit_now();
    if (sig != 0) stopping_ = true;
  }
  joiner.join();
  // A second signal that arrived while the threads were ending, before this loop looked, still
  // means "now": it would otherwise stay pending and the daemon go on to its summary.
  constexpr timespec kNow{0, 0};
  if (take_signal(signals_, kNow) != 0 && stopping_) exit_now();
}

void EventPump::drain() {
  daemon::Event e;
  while (ctl_.pop_event(e)) on_event(e);
  daemon::TrialReport r;
  while (ctl_.pop_report(r)) on_report(r);
  std::string err;
  while (ctl_.pop_persist_error(err)) {
    spdlog::error("persisting the learned state failed: {}", err);
    if (dds_ != nullptr) dds_->count_persist_failure();
  }
  if (const daemon::PersistStatus now = ctl_.persist_status(); now != persist_) on_persist(now);
}

void EventPump::on_persist(const daemon::PersistStatus& now) {
  const daemon::PersistStatus was = std::exchange(persist_, now);
  // ControllerState carries the trial on disk; STATUS= changes only with what it says.
  if (dds_ != nullptr && (now.on_disk_next_trial != was.on_disk_next_trial ||
                          now.failures != was.failures || now.unsaved != was.unsaved ||
                          now.holding != was.holding || now.last_error != was.last_error))
    dds_->publish_state(nullptr);
  if (service::persist_note(now) == service::persist_note(was)) return;
  if (now.holding && !was.holding) {
    spdlog::warn(
        "trial.on_persist_failure: pause: holding at home until the learned state can be "
        "written (retrying every second); {}",
        service::on_disk_text(now));
  }
  if (was.unsaved && !now.unsaved)
    spdlog::info("the learned state is on disk again: {}", service::on_disk_text(now));
  set_status(status_line_);
}

void EventPump::set_status(const std::string& line) {
  status_line_ = line;
  const std::string note = service::persist_note(persist_);
  if (line.empty() && note.empty()) return;
  notifier_.status(line.empty() ? note.substr(2) : line + note);  // no leading "; "
}

void EventPump::on_event(const daemon::Event& e) {
  using T = daemon::Event::Type;
  log_event(e, cfg_);
  if (dds_ != nullptr && (e.type == T::state || e.type == T::fault || e.type == T::fault_cleared))
    dds_->publish_state(&e);
  if (e.type == T::fault && !stopping_ &&
      cfg_.trial.on_fault == daemon::TrialConfig::OnFault::wait) {
    spdlog::warn(
        "waiting in Fault with the drives disabled: akf-ilc-ctl reset-fault once "
        "the cause is gone (or stop)");
  }
  // Idle after bring-up: the drives are enabled, the start is complete for systemd.
  if (e.type == T::state && e.state == daemon::Lifecycle::idle) {
    if (notifier_.ready(ctl_.cycles()) < 0)
      spdlog::warn("sd_notify READY=1 failed: systemd may time the start out");
  }
  if (const auto line = service::event_status(e, cfg_)) set_status(*line);
}

void EventPump::on_report(const daemon::TrialReport& r) {
  spdlog::info("trial {:4d}{}  overruns {}  solve {:.3f} ms  {}{}", r.trial, fmt_mae(r, cfg_),
               r.overruns, r.solve_ms, r.predictor.empty() ? "" : r.predictor.front(),
               r.learned ? "" : "  (not learned)");
  for (std::size_t j = 0; j < r.axes.size() && j < cfg_.axes.size(); ++j) {
    if (!r.axes[j].model_guard.empty()) {
      spdlog::warn("trial {} axis {}: model guard: {} (fallback {} so far)", r.trial,
                   cfg_.axes[j].name, r.axes[j].model_guard, r.axes[j].model_fallbacks);
    }
    if (!r.axes[j].wt_event.empty()) {
      spdlog::warn("trial {} axis {}: within-trial guard: {} (interventions so far: {})", r.trial,
                   cfg_.axes[j].name, r.axes[j].wt_event, r.axes[j].wt_backoffs);
    }
  }
  // After a fault, the status keeps saying why rather than the last trial's result.
  if (ctl_.fault_reason() == daemon::FaultReason::none) set_status(service::trial_status(r, cfg_));
  if (dds_ != nullptr) dds_->post_trial(r);
  if (reports_.empty()) first_traces_ = ctl_.last_traces();
  reports_.push_back(r);
}

}  // namespace akfilc::apps::akfilcd
