#include "trial_loop.hpp"

#include <chrono>
#include <cmath>

#include <akfilc/runtime/realtime.hpp>

namespace akfilc::daemon {

namespace {

drive::MasterConfig master_config(const DaemonConfig& c) {
  drive::MasterConfig m;
  for (const auto& a : c.axes) {
    m.axes.push_back({a.name, a.node, a.position_step, a.command_step, a.identity, a.sdo,
                      static_cast<std::int8_t>(a.mode), axis_travel(c, m.axes.size()), a.homing});
  }
  m.heartbeat_timeout = c.bus.heartbeat_timeout;
  m.period = c.trial.period;
  m.heartbeat_producer = c.bus.heartbeat_period;
  m.sdo = {c.bus.sdo_timeout, c.bus.sdo_retries};
  return m;
}

FaultReason from_master(drive::MasterFault f) noexcept {
  switch (f) {
    case drive::MasterFault::heartbeat_lost:
      return FaultReason::heartbeat_lost;
    case drive::MasterFault::emcy:
      return FaultReason::emcy;
    case drive::MasterFault::drive_fault:
      return FaultReason::drive_fault;
    case drive::MasterFault::bus_off:
      return FaultReason::bus_off;
    case drive::MasterFault::boot_up:
      return FaultReason::boot_up;
    case drive::MasterFault::error_passive:
      return FaultReason::error_passive;
    case drive::MasterFault::commissioning:
      return FaultReason::commissioning;
    case drive::MasterFault::homing_error:
      return FaultReason::homing_error;
    case drive::MasterFault::homing_timeout:
      return FaultReason::homing_timeout;
    case drive::MasterFault::homing_mode:
      return FaultReason::homing_mode;
    case drive::MasterFault::none:
      break;
  }
  return FaultReason::none;
}

double seconds(std::int64_t ns) noexcept {
  return static_cast<double>(ns) * 1e-9;
}

}  // namespace

TrialLoop::TrialLoop(const DaemonConfig& config, can::Bus& bus,
                     const std::vector<Eigen::VectorXd>& reference, TrialHandoff& handoff,
                     SharedState& shared, LoopHooks hooks)
    : cfg_(config),
      master_(bus, master_config(config)),
      reference_(reference),
      handoff_(handoff),
      shared_(shared),
      hooks_(hooks),
      n_axes_(config.axes.size()),
      N_(config.trial.samples) {
  for (const AxisConfig& a : cfg_.axes) {
    estimators_.emplace_back(a.nominal, a.x0, cfg_.learning.filter, cfg_.learning.state_filter);
    trial_start_.emplace_back();
    estimators_.back().save(trial_start_.back());
    corrections_.emplace_back();
  }
}

void TrialLoop::restore(std::size_t axis, const FilterSnapshot& filters) noexcept {
  estimators_[axis].restore(filters);
}

void TrialLoop::run() noexcept {
  Event rt = Event::of(Event::Type::realtime, trial_);
  rt.rt = runtime::apply_realtime(
      {cfg_.realtime.priority, cfg_.realtime.cpu, cfg_.realtime.lock_memory});
  emit(rt);
  enter(Phase::connecting);
  // The bring-up runs in the loop's own ticks (connecting_tick): the cycle counter, and with it
  // the systemd watchdog, advances while the drives come up, and a stop is honoured at once.
  master_.begin_bring_up(seconds(runtime::monotonic_ns()), cfg_.bus.bring_up_timeout);
  const auto period_ns = static_cast<std::int64_t>(std::llround(cfg_.trial.period * 1e9));
  runtime::LoopStats& stats = shared_.stats;
  std::int64_t next = runtime::monotonic_ns();
  wait_since_ns_ = next;
  bool overran = false;
  while (running_) {
    next += period_ns;
    runtime::sleep_until_ns(next);
    const std::int64_t woke = runtime::monotonic_ns();
    stats.wakeup.add(woke - next);
    // A loop that did not run for a period or more (woke a tick late, or the last tick overran)
    // gives a heartbeat timeout found now one more tick (CanMaster::check_heartbeats).
    tick(woke, overran || woke - next > period_ns);
    const std::int64_t end = runtime::monotonic_ns();
    const std::int64_t exec = end - woke;
    stats.exec_sum_ns.fetch_add(exec, std::memory_order_relaxed);
    stats.exec.add(exec);
    if (exec > stats.exec_max_ns.load(std::memory_order_relaxed))
      stats.exec_max_ns.store(exec, std::memory_order_relaxed);
    stats.cycles.fetch_add(1, std::memory_order_relaxed);
    overran = end > next + period_ns;
    if (overran) {
      // Missed at least one deadline: count it and re-anchor rather than burst to catch up.
      stats.overruns.fetch_add(1, std::memory_order_relaxed);
      next = end - period_ns / 2;
    }
  }
  shared_.loop_done.store(true, std::memory_order_release);
  handoff_.loop_ended();
}

void TrialLoop::tick(std::int64_t now_ns, bool after_stall) noexcept {
  const double now_s = seconds(now_ns);
  master_.poll(now_s);
  // The master's own counters (loop thread only), published for the slow side.
  shared_.stats.rejected_frames.store(master_.rejected_frames(), std::memory_order_relaxed);
  shared_.stats.late_replies.store(master_.late_replies(), std::memory_order_relaxed);
  // While connecting, a node's heartbeat may not have started yet (the bring-up times it out).
  if (phase_ != Phase::connecting) master_.check_heartbeats(now_s, after_stall);
  if (stop_tick() || check_faults()) return;
  switch (phase_) {
    case Phase::connecting:
      connecting_tick(now_ns);
      break;
    case Phase::fault:
      if (shared_.commands.reset_fault.exchange(false, std::memory_order_acq_rel))
        recover_from_fault(now_ns);
      break;
    case Phase::idle:
    case Phase::learning:
    case Phase::paused:
    case Phase::finished:
      home_tick(now_ns);
      break;
    case Phase::homing:
      homing_tick(now_ns);
      break;
    case Phase::running:
      running_tick();
      break;
    case Phase::resetting:
      resetting_tick();
      break;
    case Phase::stopped:
    case Phase::exited:
      break;
  }
}

bool TrialLoop::stop_tick() noexcept {
  if (!shared_.commands.stop.load(std::memory_order_acquire)) return false;
  // Every tick is one whole sample: the one in progress is complete.
  abandon_trial();
  master_.quick_stop();
  master_.disable();
  if (phase_ != Phase::fault) enter(Phase::stopped);  // a Fault stays what operators see
  running_ = false;
  return true;
}

bool TrialLoop::check_faults() noexcept {
  if (phase_ == Phase::fault) return false;
  if (master_.faulted()) {
    const auto& f = master_.fault();
    enter_fault(from_master(f.fault), f.axis, f.emcy_code, f.silence, f.sdo);
    return true;
  }
  if (shared_.learner_fault.load(std::memory_order_acquire)) {
    enter_fault(FaultReason::divergence, -1, 0, 0.0);
    return true;
  }
  return false;
}

void TrialLoop::home_tick(std::int64_t now_ns) noexcept {
  if (shared_.commands.reset_learning.load(std::memory_order_acquire)) {
    begin_reset_of_learning();
    return;
  }
  // Until the learner has learned the trial just run, the state stays Learning: Paused, Finished
  // or Idle promise that every trial run so far is learned, and no trial starts on an old plan.
  const bool learned = shared_.next_trial.load(std::memory_order_acquire) >= trial_;
  if (learned && shared_.persist_hold.load(std::memory_order_acquire)) {
    // trial.on_persist_failure: pause. What was learned is not on disk: hold at home (Paused)
    // until the learner's retry writes it; a stop or a reset of learning is still taken.
    enter(Phase::paused);
    wait_at_home_from(now_ns);
    return;
  }
  if (learned && !leave_home(now_ns)) return;
  TrialSlot* slot = learned ? handoff_.loop_take(trial_) : nullptr;
  if (slot != nullptr) {
    slot_ = slot;
    begin_trial();
  } else {
    report_late(now_ns);  // the axes stay at home: no SYNC, so the drives do not move
  }
}

void TrialLoop::begin_reset_of_learning() noexcept {
  // The slot goes to the learner once the learner has planned this trial.
  TrialSlot* slot = handoff_.loop_take(trial_);
  if (slot == nullptr) return;
  shared_.commands.reset_learning.store(false, std::memory_order_release);
  slot->reset = true;
  handoff_.loop_give(*slot);
  enter(Phase::resetting);
}

bool TrialLoop::leave_home(std::int64_t now_ns) noexcept {
  Commands& c = shared_.commands;
  // A start command: n more trials from here. The loop applies it, so that the limit, the pause
  // and the hold change together and at home.
  if (const std::int64_t n = c.start.exchange(0, std::memory_order_acq_rel); n > 0) {
    c.trial_limit.store(trial_ + n, std::memory_order_release);
    c.pause.store(false, std::memory_order_release);
    c.hold.store(false, std::memory_order_release);
  }
  const std::int64_t limit = c.trial_limit.load(std::memory_order_acquire);
  const bool done = limit >= 0 && trial_ >= limit;
  const bool hold = c.hold.load(std::memory_order_acquire);
  if (done && !hold && cfg_.trial.when_done == TrialConfig::WhenDone::exit) {
    master_.disable();
    enter(Phase::exited);
    running_ = false;
    return false;
  }
  if (hold) {
    enter(Phase::idle);
  } else if (done) {
    enter(Phase::finished);
  } else if (c.pause.load(std::memory_order_acquire)) {
    enter(Phase::paused);
  } else {
    return true;
  }
  wait_at_home_from(now_ns);  // waiting on purpose is not learning being late
  return false;
}

void TrialLoop::report_late(std::int64_t now_ns) noexcept {
  shared_.stats.late_inputs.fetch_add(1, std::memory_order_relaxed);
  const auto timeout_ns = static_cast<std::int64_t>(cfg_.trial.learning_timeout * 1e9);
  if (!late_reported_ && now_ns - wait_since_ns_ > timeout_ns) {
    late_reported_ = true;
    emit(Event::of(Event::Type::learning_late, trial_));
  }
}

void TrialLoop::wait_at_home_from(std::int64_t now_ns) noexcept {
  wait_since_ns_ = now_ns;
  late_reported_ = false;
}

void TrialLoop::connecting_tick(std::int64_t now_ns) noexcept {
  switch (master_.bring_up_step(seconds(now_ns))) {
    case drive::CanMaster::BringUp::pending: {
      // Commissioning: a quarter of the tick waits on the SDO answers, so that a slow loop
      // does not take one tick per exchange (only while connecting: no trial is running).
      const auto budget = std::chrono::duration<double>(cfg_.trial.period / 4);
      master_.await_commissioning(seconds(now_ns),
                                  std::chrono::duration_cast<std::chrono::nanoseconds>(budget));
      return;
    }
    case drive::CanMaster::BringUp::failed: {
      const FaultReason r =
          master_.faulted() ? from_master(master_.fault().fault) : FaultReason::bring_up_failed;
      phase_ = after_connecting_;  // not in a trial (nothing to restore); a reset goes on after
      enter_fault(r, master_.fault().axis, master_.fault().emcy_code, 0.0, master_.fault().sdo);
      return;
    }
    case drive::CanMaster::BringUp::done:
      break;
  }
  enter(after_connecting_);
  after_connecting_ = Phase::idle;
  wait_at_home_from(now_ns);
}

void TrialLoop::resetting_tick() noexcept {
  if (!shared_.reset_done.load(std::memory_order_acquire)) return;
  shared_.reset_done.store(false, std::memory_order_relaxed);
  for (AxisEstimator& e : estimators_) e.reset();
  trial_ = 0;
  shared_.commands.trial_limit.store(0, std::memory_order_release);
  shared_.commands.hold.store(true, std::memory_order_release);
  emit(Event::of(Event::Type::learning_reset, 0));
  enter(Phase::idle, /*announce=*/true);  // trial 0 now, even if Idle already
}

void TrialLoop::recover_from_fault(std::int64_t now_ns) noexcept {
  // request_reset_fault checked the cause (the bus is back); the bring-up resets the drives'
  // faults (the controlword's fault-reset edge) and NMT-starts a rebooted node. The interrupted
  // trial's filters were restored in enter_fault and its slot is still the loop's, so
  // begin_trial runs it again from its start.
  Event e = Event::of(Event::Type::fault_cleared, trial_);
  e.reason = shared_.fault_reason.exchange(FaultReason::none, std::memory_order_acq_rel);
  master_.recover(seconds(now_ns), cfg_.bus.bring_up_timeout);
  emit(e);
  enter(Phase::connecting);
}

void TrialLoop::enter(Phase p, bool announce) noexcept {
  phase_ = p;
  const Lifecycle s = lifecycle_of(p);
  if (!announce && shared_.state.load(std::memory_order_relaxed) == s) return;
  shared_.state.store(s, std::memory_order_release);
  Event e = Event::of(Event::Type::state, trial_);
  e.state = s;
  emit(e);
}

}  // namespace akfilc::daemon
