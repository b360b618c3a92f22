#include "controller_impl.hpp"

namespace akfilc::daemon {

Controller::Controller(const DaemonConfig& config, can::Bus& bus,
                       const persistence::LearningState* restored, LoopHooks hooks)
    : impl_(std::make_unique<Impl>(config, bus, hooks)) {
  Impl& m = *impl_;
  if (restored != nullptr) {
    m.learner.restore(*restored);
    m.first_trial = restored->next_trial;
  }
  for (std::size_t j = 0; j < m.cfg.axes.size(); ++j) m.loop.restore(j, m.learner.filters()[j]);
  m.loop.set_first_trial(m.first_trial);
  m.shared.next_trial = m.first_trial;
  Commands& c = m.shared.commands;
  c.trial_limit = m.cfg.trial.trials > 0 ? m.cfg.trial.trials : -1;
  if (!m.cfg.trial.autostart) {
    // Wait at home for an operator's start: nothing planned yet.
    c.trial_limit = m.first_trial;
    c.hold = true;
  }
  m.learner.plan_first_trial(m.first_trial);
}

Controller::~Controller() {
  request_stop();
  join();
}

void Controller::start() {
  Impl& m = *impl_;
  m.loop_thread = std::thread([&m] { m.loop.run(); });
  m.learner_thread = std::thread([&m] { m.learner.run(m.first_trial); });
}

void Controller::join() {
  if (impl_->loop_thread.joinable()) impl_->loop_thread.join();
  if (impl_->learner_thread.joinable()) impl_->learner_thread.join();
}

void Controller::request_stop() noexcept {
  impl_->shared.commands.stop.store(true, std::memory_order_release);
}

std::int64_t Controller::trials_planned() const noexcept {
  return impl_->shared.commands.trial_limit.load(std::memory_order_acquire);
}

bool Controller::pause_requested() const noexcept {
  return impl_->shared.commands.pause.load(std::memory_order_acquire);
}

Lifecycle Controller::state() const noexcept {
  return impl_->shared.state.load(std::memory_order_acquire);
}

bool Controller::done() const noexcept {
  return impl_->shared.loop_done.load(std::memory_order_acquire);
}

FaultReason Controller::fault_reason() const noexcept {
  return impl_->shared.fault_reason.load(std::memory_order_acquire);
}

std::int64_t Controller::next_trial() const noexcept {
  return impl_->shared.next_trial.load(std::memory_order_acquire);
}

const runtime::LoopStats& Controller::stats() const noexcept {
  return impl_->shared.stats;
}

std::uint64_t Controller::cycles() const noexcept {
  return impl_->shared.stats.cycles.load(std::memory_order_relaxed);
}

bool Controller::pop_event(Event& e) noexcept {
  return impl_->shared.events.pop(e);
}
bool Controller::pop_report(TrialReport& r) {
  return impl_->learner.pop_report(r);
}
bool Controller::pop_persist_error(std::string& e) {
  return impl_->learner.pop_persist_error(e);
}

PersistStatus Controller::persist_status() const {
  return impl_->learner.persist_status();
}

std::vector<Controller::Trace> Controller::last_traces() const {
  return impl_->learner.last_traces();
}

persistence::LearningState Controller::learned_state() const {
  return impl_->learner.learned_state();
}

std::uint64_t Controller::config_hash() const noexcept {
  return impl_->hash;
}

}  // namespace akfilc::daemon
