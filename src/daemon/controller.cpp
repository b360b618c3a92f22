#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include <akfilc/daemon/controller.hpp>
#include <akfilc/learning/missing_samples.hpp>

namespace akfilc::daemon {

const char* to_string(Lifecycle s) noexcept {
  switch (s) {
    case Lifecycle::init:
      return "Init";
    case Lifecycle::connecting:
      return "Connecting";
    case Lifecycle::idle:
      return "Idle";
    case Lifecycle::homing:
      return "Homing";
    case Lifecycle::running:
      return "Running";
    case Lifecycle::learning:
      return "Learning";
    case Lifecycle::finished:
      return "Finished";
    case Lifecycle::fault:
      return "Fault";
    case Lifecycle::stopped:
      return "Stopped";
    case Lifecycle::paused:
      return "Paused";
  }
  return "?";
}

const char* to_string(FaultReason r) noexcept {
  switch (r) {
    case FaultReason::none:
      return "none";
    case FaultReason::bring_up_failed:
      return "drives did not reach Operation enabled";
    case FaultReason::following_error:
      return "following error above the axis limit";
    case FaultReason::drive_fault:
      return "drive reports a fault";
    case FaultReason::emcy:
      return "EMCY from a drive";
    case FaultReason::heartbeat_lost:
      return "drive heartbeat lost";
    case FaultReason::bus_off:
      return "CAN bus off";
    case FaultReason::boot_up:
      return "drive rebooted";
    case FaultReason::divergence:
      return "learning diverged";
    case FaultReason::error_passive:
      return "CAN bus error-passive";
  }
  return "?";
}

namespace {

drive::MasterConfig master_config(const DaemonConfig& c) {
  drive::MasterConfig m;
  for (const auto& a : c.axes) m.axes.push_back({a.name, a.node, a.position_step, a.command_step});
  m.heartbeat_timeout = c.bus.heartbeat_timeout;
  return m;
}

LearnerConfig learner_config(const DaemonConfig& c) {
  LearnerConfig l;
  l.weights = c.learning.weights;
  l.solver = c.learning.solver;
  l.adaptive = true;
  l.predictor = c.learning.predictor;
  l.predictor_config = c.learning.predictor_config;
  l.divergence = c.learning.divergence;
  return l;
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
    case drive::MasterFault::none:
      break;
  }
  return FaultReason::none;
}

}  // namespace

Controller::Controller(const DaemonConfig& config, can::Bus& bus,
                       const persistence::LearningState* restored, LoopHooks hooks)
    : cfg_(config),
      bus_(bus),
      master_(bus, master_config(config)),
      hooks_(hooks),
      hash_(learning_hash(config)),
      n_axes_(config.axes.size()),
      N_(config.trial.samples) {
  if (cfg_.trial.reference.samples() != N_ ||
      cfg_.trial.reference.axes() != static_cast<int>(n_axes_)) {
    throw std::invalid_argument("controller: the reference does not match N or the axes");
  }
  const LearnerConfig lc = learner_config(cfg_);
  for (std::size_t j = 0; j < n_axes_; ++j) {
    const AxisConfig& a = cfg_.axes[j];
    reference_.push_back(cfg_.trial.reference.table().col(static_cast<Eigen::Index>(j)));
    estimators_.emplace_back(a.nominal, a.x0, cfg_.learning.filter, cfg_.learning.state_filter);
    learners_.emplace_back(a.nominal, a.x0, reference_.back().tail(N_), lc);
    snapshot_.emplace_back(
        static_cast<std::size_t>(estimators_.back().parameter_filter().state_size()));
  }
  for (auto& s : slots_) {
    s.axes.resize(n_axes_);
    for (std::size_t j = 0; j < n_axes_; ++j) {
      AxisSlot& a = s.axes[j];
      a.input = Eigen::VectorXd::Zero(N_);
      a.applied = Eigen::VectorXd::Zero(N_);
      a.y = Eigen::VectorXd::Zero(N_ + 1);
      a.yf = Eigen::VectorXd::Zero(N_ + 1);
      a.valid.assign(static_cast<std::size_t>(N_) + 1, 0);
      a.filter_end.assign(snapshot_[j].size(), 0.0);
    }
  }
  persisted_.config_hash = hash_;
  if (restored != nullptr) {
    for (std::size_t j = 0; j < n_axes_; ++j) {
      const persistence::AxisState* st = nullptr;
      for (const auto& s : restored->axes) {
        if (s.name == cfg_.axes[j].name) st = &s;
      }
      if (st == nullptr)
        throw std::invalid_argument("state has no axis '" + cfg_.axes[j].name + "'");
      learners_[j].import_state(st->arrays);
      const auto& filter = st->get("filter");
      if (filter.size() != snapshot_[j].size())
        throw std::invalid_argument("stored filter state has another size");
      estimators_[j].parameter_filter().read_state(filter.data());
      const auto& sf = st->get("state_filter");
      if (sf.size() != 2) throw std::invalid_argument("stored state-filter state has another size");
      estimators_[j].state_filter().set_covariances(sf[0], sf[1]);
    }
    trial_ = restored->next_trial;
    persisted_ = *restored;
  } else {
    persisted_ = learned_state_for(0);
  }
  next_trial_ = trial_;
  trial_limit_ = cfg_.trial.trials > 0 ? cfg_.trial.trials : -1;
  if (!cfg_.trial.autostart) {
    // Wait at home for an operator's start: nothing planned yet.
    trial_limit_ = trial_;
    hold_ = true;
  }
  TrialSlot& first = slots_[static_cast<std::size_t>(trial_ & 1)];
  for (std::size_t j = 0; j < n_axes_; ++j) {
    first.axes[j].input = learners_[j].input();
    learners_[j].prior().to_theta(first.axes[j].prior.data());
  }
  first.trial = trial_;
  first.owner.store(1, std::memory_order_release);
}

Controller::~Controller() {
  request_stop();
  join();
}

void Controller::start() {
  // The learner's first trial is read here, before the loop thread exists: once it runs, trial_
  // is the loop's alone (end_trial() increments it), and a learner thread that started late
  // would otherwise read it unordered with that write (TSan found it) and wait for the wrong slot.
  const std::int64_t first_trial = trial_;
  loop_thread_ = std::thread([this] { loop_main(); });
  learner_thread_ = std::thread([this, first_trial] { learner_main(first_trial); });
}

void Controller::join() {
  if (loop_thread_.joinable()) loop_thread_.join();
  if (learner_thread_.joinable()) learner_thread_.join();
}

bool Controller::done() const noexcept {
  return loop_done_.load(std::memory_order_acquire);
}

void Controller::set_state(Lifecycle s, std::int64_t trial) noexcept {
  state_.store(s, std::memory_order_release);
  Event e;
  e.type = Event::Type::state;
  e.state = s;
  e.trial = static_cast<std::int32_t>(trial);
  events_.push(e);
}

void Controller::enter_fault(FaultReason r, int axis, std::uint16_t code, double value) {
  if (phase_ == Phase::fault) return;
  // A reset of learning in progress goes on after a fault reset (the learner owns it).
  after_connecting_ = phase_ == Phase::resetting ? Phase::resetting : Phase::wait_input;
  master_.quick_stop();
  master_.disable();
  if (in_trial() && hooks_.trial_finished != nullptr) hooks_.trial_finished();
  // The trial in progress is not learned from: the filter goes back to its trial-start state.
  if (in_trial()) {
    for (std::size_t j = 0; j < n_axes_; ++j)
      estimators_[j].parameter_filter().read_state(snapshot_[j].data());
  }
  phase_ = Phase::fault;
  fault_reason_.store(r, std::memory_order_release);
  Event e;
  e.type = Event::Type::fault;
  e.reason = r;
  e.axis = axis;
  e.code = code;
  e.value = value;
  e.trial = static_cast<std::int32_t>(trial_);
  events_.push(e);
  set_state(Lifecycle::fault, trial_);
}

void Controller::loop_main() {
  Event rt;
  rt.type = Event::Type::realtime;
  rt.rt = runtime::apply_realtime(
      {cfg_.realtime.priority, cfg_.realtime.cpu, cfg_.realtime.lock_memory});
  events_.push(rt);
  set_state(Lifecycle::connecting, trial_);
  // The bring-up runs in the loop's own ticks (connecting_tick): the cycle counter, and with it
  // the systemd watchdog, advances while the drives come up, and a stop is honoured at once.
  master_.begin_bring_up(static_cast<double>(runtime::monotonic_ns()) * 1e-9,
                         cfg_.bus.bring_up_timeout);
  phase_ = Phase::connecting;
  const auto period_ns = static_cast<std::int64_t>(std::llround(cfg_.trial.period * 1e9));
  std::int64_t next = runtime::monotonic_ns();
  wait_since_ns_ = next;
  bool overran = false;
  while (phase_ != Phase::stopping) {
    next += period_ns;
    runtime::sleep_until_ns(next);
    const std::int64_t woke = runtime::monotonic_ns();
    stats_.wakeup.add(woke - next);
    // This loop did not run for a period or more (woke a tick late, or the last tick overran):
    // the heartbeat consumer gives a timeout found now one more tick (CanMaster::check_heartbeats).
    tick(woke, overran || woke - next > period_ns);
    const std::int64_t end = runtime::monotonic_ns();
    const std::int64_t exec = end - woke;
    stats_.exec_sum_ns.fetch_add(exec, std::memory_order_relaxed);
    stats_.exec.add(exec);
    if (exec > stats_.exec_max_ns.load(std::memory_order_relaxed)) {
      stats_.exec_max_ns.store(exec, std::memory_order_relaxed);
    }
    stats_.cycles.fetch_add(1, std::memory_order_relaxed);
    if (end > next + period_ns) {
      // Missed at least one deadline: count it and re-anchor rather than burst to catch up.
      stats_.overruns.fetch_add(1, std::memory_order_relaxed);
      next = end - period_ns / 2;
      overran = true;
    } else {
      overran = false;
    }
  }
  loop_done_.store(true, std::memory_order_release);
  handed_.release();  // wake the learner so that it sees the end
}

void Controller::tick(std::int64_t now_ns, bool after_stall) {
  const double now_s = static_cast<double>(now_ns) * 1e-9;
  master_.poll(now_s);
  // The master's own counters (loop thread only), published for the slow side.
  stats_.rejected_frames.store(master_.rejected_frames(), std::memory_order_relaxed);
  stats_.late_replies.store(master_.late_replies(), std::memory_order_relaxed);
  // While connecting, a node's heartbeat may not have started yet (the bring-up times it out).
  if (phase_ != Phase::connecting) master_.check_heartbeats(now_s, after_stall);
  if (stop_requested_.load(std::memory_order_acquire)) {
    // Finish here (the sample in progress is complete: every tick is one whole sample).
    if (in_trial() && hooks_.trial_finished != nullptr) hooks_.trial_finished();
    if (in_trial()) {
      for (std::size_t j = 0; j < n_axes_; ++j)
        estimators_[j].parameter_filter().read_state(snapshot_[j].data());
    }
    master_.quick_stop();
    master_.disable();
    const bool was_fault = phase_ == Phase::fault;
    phase_ = Phase::stopping;
    if (!was_fault) set_state(Lifecycle::stopped, trial_);
    return;
  }
  if (phase_ != Phase::fault) {
    if (master_.faulted()) {
      const auto& f = master_.fault();
      enter_fault(from_master(f.fault), f.axis, f.emcy_code, f.silence);
      return;
    }
    if (learner_fault_.load(std::memory_order_acquire)) {
      enter_fault(FaultReason::divergence, -1, 0, 0.0);
      return;
    }
  }
  switch (phase_) {
    case Phase::connecting:
      connecting_tick(now_ns);
      break;
    case Phase::fault:
      if (fault_reset_requested_.exchange(false, std::memory_order_acq_rel))
        recover_from_fault(now_ns);
      break;
    case Phase::wait_input: {
      if (reset_requested_.load(std::memory_order_acquire)) {
        // Reset of learning: hand this trial's slot (and with it the estimators, which the loop
        // does not touch at home) to the learner, once the learner has planned it.
        TrialSlot& s = slots_[static_cast<std::size_t>(trial_ & 1)];
        if (s.owner.load(std::memory_order_acquire) == 1 && s.trial == trial_) {
          reset_requested_.store(false, std::memory_order_release);
          s.reset = true;
          s.owner.store(0, std::memory_order_release);
          handed_.release();
          phase_ = Phase::resetting;
        }
        return;
      }
      // Until the learner has learned the trial just run, the state stays Learning: Paused,
      // Finished or Idle promise that every trial run so far is learned (next_trial() counts it),
      // and a trial must not start on the previous plan. (A slow learner showed Paused first.)
      const bool learned = next_trial_.load(std::memory_order_acquire) >= trial_;
      if (learned && at_home_waiting(now_ns)) return;
      const TrialSlot& s = slots_[static_cast<std::size_t>(trial_ & 1)];
      if (learned && s.owner.load(std::memory_order_acquire) == 1 && s.trial == trial_) {
        begin_trial();
      } else {
        // Learning is late: the axes stay at home (no SYNC, so the drives do not move).
        stats_.late_inputs.fetch_add(1, std::memory_order_relaxed);
        if (!late_reported_ && now_ns - wait_since_ns_ >
                                   static_cast<std::int64_t>(cfg_.trial.learning_timeout * 1e9)) {
          late_reported_ = true;
          Event e;
          e.type = Event::Type::learning_late;
          e.trial = static_cast<std::int32_t>(trial_);
          events_.push(e);
        }
      }
      break;
    }
    case Phase::running:
      running_tick(now_s);
      break;
    case Phase::resetting:
      if (reset_done_.load(std::memory_order_acquire)) {
        reset_done_.store(false, std::memory_order_relaxed);
        trial_ = 0;
        trial_limit_.store(0, std::memory_order_release);
        hold_.store(true, std::memory_order_release);
        phase_ = Phase::wait_input;
        Event e;
        e.type = Event::Type::learning_reset;
        e.trial = 0;
        events_.push(e);
        set_state(Lifecycle::idle, 0);
      }
      break;
    case Phase::homing:
      homing_tick(now_ns);
      break;
    case Phase::stopping:
      break;
  }
}

void Controller::connecting_tick(std::int64_t now_ns) {
  const double now_s = static_cast<double>(now_ns) * 1e-9;
  switch (master_.bring_up_step(now_s)) {
    case drive::CanMaster::BringUp::pending:
      return;
    case drive::CanMaster::BringUp::failed: {
      const FaultReason r =
          master_.faulted() ? from_master(master_.fault().fault) : FaultReason::bring_up_failed;
      phase_ = after_connecting_;  // not Running (nothing to restore); a reset of learning goes on
      enter_fault(r, master_.fault().axis, master_.fault().emcy_code, 0.0);
      return;
    }
    case drive::CanMaster::BringUp::done:
      break;
  }
  phase_ = after_connecting_;
  after_connecting_ = Phase::wait_input;
  wait_since_ns_ = now_ns;
  late_reported_ = false;
  set_state(Lifecycle::idle, trial_);
}

void Controller::recover_from_fault(std::int64_t now_ns) {
  // The cause was checked by request_reset_fault (the bus is back); the drives' own faults are
  // reset by the bring-up (the controlword's fault-reset edge), a rebooted node is NMT-started.
  // The interrupted trial's filter state was restored in enter_fault and its slot is still the
  // loop's, so begin_trial runs it again from its start.
  const FaultReason cleared = fault_reason_.exchange(FaultReason::none, std::memory_order_acq_rel);
  master_.recover(static_cast<double>(now_ns) * 1e-9, cfg_.bus.bring_up_timeout);
  phase_ = Phase::connecting;
  Event e;
  e.type = Event::Type::fault_cleared;
  e.reason = cleared;
  e.trial = static_cast<std::int32_t>(trial_);
  events_.push(e);
  set_state(Lifecycle::connecting, trial_);
}

bool Controller::at_home_waiting(std::int64_t now_ns) {
  // A start command: n more trials from here. The loop applies it (not the caller), so that the
  // limit, the pause and the hold change together and at home.
  if (const std::int64_t n = start_request_.exchange(0, std::memory_order_acq_rel); n > 0) {
    trial_limit_.store(trial_ + n, std::memory_order_release);
    pause_.store(false, std::memory_order_release);
    hold_.store(false, std::memory_order_release);
  }
  const std::int64_t limit = trial_limit_.load(std::memory_order_acquire);
  const bool done = limit >= 0 && trial_ >= limit;
  const bool hold = hold_.load(std::memory_order_acquire);
  if (done && !hold && cfg_.trial.when_done == TrialConfig::WhenDone::exit) {
    master_.disable();
    phase_ = Phase::stopping;
    set_state(Lifecycle::finished, trial_);
    return true;
  }
  Lifecycle want = Lifecycle::running;
  if (hold) {
    want = Lifecycle::idle;
  } else if (done) {
    want = Lifecycle::finished;
  } else if (pause_.load(std::memory_order_acquire)) {
    want = Lifecycle::paused;
  } else {
    return false;
  }
  if (state() != want) set_state(want, trial_);
  // Waiting on purpose is not learning being late.
  wait_since_ns_ = now_ns;
  late_reported_ = false;
  return true;
}

CommandResult Controller::request_start(std::int64_t n) {
  if (n <= 0 || n > 100000000) return {false, "start needs a number of trials in 1..100000000"};
  if (done() || stop_requested_.load(std::memory_order_acquire))
    return {false, "the daemon is stopping"};
  const Lifecycle s = state();
  switch (s) {
    case Lifecycle::idle:
    case Lifecycle::finished:
    case Lifecycle::paused:
      break;
    case Lifecycle::fault:
      return {false, "in Fault: the drives are disabled"};
    case Lifecycle::homing:
    case Lifecycle::running:
    case Lifecycle::learning:
      return {false, "a run is in progress (trial " + std::to_string(next_trial()) +
                         "): pause it, or wait until it is finished"};
    default:
      return {false, std::string("not ready (") + to_string(s) + ")"};
  }
  if (reset_requested_.load(std::memory_order_acquire))
    return {false, "a reset of learning is in progress"};
  start_request_.store(n, std::memory_order_release);
  return {true, "starting " + std::to_string(n) + " trial(s)"};
}

CommandResult Controller::request_pause() {
  if (done() || stop_requested_.load(std::memory_order_acquire))
    return {false, "the daemon is stopping"};
  const Lifecycle s = state();
  if (s == Lifecycle::finished) return {false, "the run is finished: nothing to pause"};
  if (pause_.exchange(true, std::memory_order_acq_rel)) return {true, "already paused"};
  if (s == Lifecycle::fault) return {true, "paused: after a fault reset the axes wait at home"};
  return {true, s == Lifecycle::running || s == Lifecycle::homing
                    ? "pausing after trial " + std::to_string(next_trial())
                    : std::string("paused at home")};
}

CommandResult Controller::request_reset_fault() {
  if (done() || stop_requested_.load(std::memory_order_acquire))
    return {false, "the daemon is stopping"};
  if (state() != Lifecycle::fault)
    return {false, std::string("not in Fault (") + to_string(state()) + ")"};
  const FaultReason r = fault_reason();
  if (r == FaultReason::divergence) {
    return {false,
            "learning diverged: the learner has stopped; restart the daemon (it resumes from the "
            "last state persisted before the divergence) or start it with --reset-learning"};
  }
  const can::BusState b = bus_.status().state;
  if (b == can::BusState::bus_off || b == can::BusState::error_passive) {
    return {false, "the CAN bus is still " + std::string(can::to_string(b)) +
                       ": fix the bus (wiring, termination, bit rate) and restart the controller "
                       "(ip link set DEV down; ip link set DEV up) first"};
  }
  if (fault_reset_requested_.exchange(true, std::memory_order_acq_rel))
    return {true, "a fault reset is already in progress"};
  return {true, std::string("resetting the fault (") + to_string(r) +
                    "): bringing the drives up again; trial " + std::to_string(next_trial()) +
                    " runs again from its start"};
}

CommandResult Controller::request_resume() {
  if (done() || stop_requested_.load(std::memory_order_acquire))
    return {false, "the daemon is stopping"};
  if (!pause_.exchange(false, std::memory_order_acq_rel)) return {false, "not paused"};
  return {true, "resuming"};
}

CommandResult Controller::request_reset_learning() {
  if (done() || stop_requested_.load(std::memory_order_acquire))
    return {false, "the daemon is stopping"};
  const Lifecycle s = state();
  if (s != Lifecycle::idle && s != Lifecycle::paused && s != Lifecycle::finished) {
    return {false, std::string("only at home (Idle, Paused or Finished), not in ") + to_string(s) +
                       ": pause first"};
  }
  if (reset_requested_.exchange(true, std::memory_order_acq_rel))
    return {false, "a reset of learning is already in progress"};
  return {true, "learning reset to the nominal models at trial 0; waiting for a start command"};
}

void Controller::begin_trial() {
  TrialSlot& s = slots_[static_cast<std::size_t>(trial_ & 1)];
  if (hooks_.trial_started != nullptr) hooks_.trial_started();
  for (std::size_t j = 0; j < n_axes_; ++j) {
    estimators_[j].parameter_filter().write_state(snapshot_[j].data());
    s.axes[j].bad = 0;
    s.axes[j].saturated = 0;
    // The jump check starts from the homed position: a lost y(0) must not leave the previous
    // trial's last sample (and index) as the reference.
    y_prev_[j] = cfg_.axes[j].x0;
    k_valid_[j] = 0;
  }
  set_state(Lifecycle::homing, trial_);
  master_.home(static_cast<double>(runtime::monotonic_ns()) * 1e-9);
  home_sent_ns_ = runtime::monotonic_ns();  // after the sends
  overruns_at_start_ = stats_.overruns.load(std::memory_order_relaxed);
  k_ = 0;
  // SYNC #0 goes out at a later tick (homing_tick), not right behind the home command: a drive
  // that took SYNC #0 before its home command would answer it from where the last trial ended and
  // run the whole trial one sample behind (seen over vcan under load: y(0) of the last trial's end,
  // y(1) rejected as a jump of 2 cm).
  phase_ = Phase::homing;
}

void Controller::homing_tick(std::int64_t now_ns) {
  // At least half a period after the home command: the tick after a late one can follow it
  // within a fraction of a millisecond (0.42 ms seen over vcan), so the next tick alone is not
  // enough; half a period is ample for the home command to be delivered.
  const auto half_period_ns = static_cast<std::int64_t>(std::llround(cfg_.trial.period * 0.5e9));
  if (now_ns - home_sent_ns_ < half_period_ns) return;
  master_.take_feedback();  // a late reply to the last trial's final SYNC is not y(0)
  master_.send_sync();      // SYNC #0: the drives report y(0)
  phase_ = Phase::running;
  set_state(Lifecycle::running, trial_);
}

void Controller::running_tick(double /*now_s*/) {
  TrialSlot& s = slots_[static_cast<std::size_t>(trial_ & 1)];
  for (std::size_t j = 0; j < n_axes_; ++j) {
    AxisSlot& a = s.axes[j];
    const AxisConfig& ax = cfg_.axes[j];
    const drive::AxisFeedback& fb = master_.feedback(j);
    bool valid = fb.fresh;
    double y = fb.position;
    if (!fb.fresh) {
      stats_.missing_feedback.fetch_add(1, std::memory_order_relaxed);
    } else if (fb.counts == std::numeric_limits<std::int32_t>::max() ||
               fb.counts == std::numeric_limits<std::int32_t>::min() ||
               (k_ > 0 && std::abs(y - y_prev_[j]) > ax.max_step * (k_ - k_valid_[j]))) {
      // Impossible: an encoder extreme, or a jump beyond what the axis can move in the samples
      // since the last good one (so that a gap of lost samples does not reject all that follow).
      valid = false;
      stats_.rejected_samples.fetch_add(1, std::memory_order_relaxed);
    }
    if (!valid) {
      ++a.bad;
      y = k_ > 0 ? y_prev_[j] : ax.x0;  // hold the last good value in the record
    } else {
      y_prev_[j] = y;
      k_valid_[j] = k_;
    }
    const auto k = static_cast<Eigen::Index>(k_);
    a.y(k) = y;
    a.valid[static_cast<std::size_t>(k_)] = valid ? 1 : 0;
    if (k_ == 0) {
      estimators_[j].begin_trial(ArxModel::from_theta(ax.nominal.na, ax.nominal.nb, a.prior.data()),
                                 y, valid);
      a.yf(0) = y;
    } else {
      a.yf(k) = estimators_[j].step(a.applied(k - 1), y, valid);
    }
    const double following = reference_[j](k) - y;
    if (valid && std::abs(following) > ax.following_error_max) {
      enter_fault(FaultReason::following_error, static_cast<int>(j), 0, following);
      return;
    }
  }
  master_.take_feedback();
  if (k_ < N_) {
    for (std::size_t j = 0; j < n_axes_; ++j) {
      AxisSlot& a = s.axes[j];
      const double limit = cfg_.axes[j].u_max;
      double u = a.input(k_);
      if (!(std::abs(u) <= limit)) {  // also catches NaN
        u = std::isnan(u) ? 0.0 : std::copysign(limit, u);
        ++a.saturated;
        stats_.saturations.fetch_add(1, std::memory_order_relaxed);
      }
      a.applied(k_) = u;
      u_now_[j] = u;
    }
    master_.send_commands(u_now_.data());
    master_.send_sync();
    ++k_;
  } else {
    end_trial();
  }
}

void Controller::end_trial() {
  TrialSlot& s = slots_[static_cast<std::size_t>(trial_ & 1)];
  bool learnable = true;
  for (std::size_t j = 0; j < n_axes_; ++j) {
    AxisSlot& a = s.axes[j];
    AxisEstimator& e = estimators_[j];
    e.parameter_filter().write_state(a.filter_end.data());
    a.qx = e.state_filter().qx();
    a.rx = e.state_filter().rx();
    a.updates = e.parameter_filter().stats().updates;
    if (a.bad > cfg_.trial.max_bad_fraction * (N_ + 1)) learnable = false;
  }
  if (!learnable) {
    for (std::size_t j = 0; j < n_axes_; ++j)
      estimators_[j].parameter_filter().read_state(snapshot_[j].data());
    Event e;
    e.type = Event::Type::trial_rejected;
    e.trial = static_cast<std::int32_t>(trial_);
    events_.push(e);
  }
  s.learnable = learnable;
  s.overruns = stats_.overruns.load(std::memory_order_relaxed) - overruns_at_start_;
  s.end_realtime_ns = runtime::realtime_ns();
  if (hooks_.trial_finished != nullptr) hooks_.trial_finished();
  s.owner.store(0, std::memory_order_release);
  handed_.release();
  set_state(Lifecycle::learning, trial_);
  ++trial_;
  phase_ = Phase::wait_input;
  wait_since_ns_ = runtime::monotonic_ns();
  late_reported_ = false;
}

persistence::LearningState Controller::learned_state_for(std::int64_t next_trial) const {
  persistence::LearningState st;
  st.config_hash = hash_;
  st.next_trial = next_trial;
  for (std::size_t j = 0; j < n_axes_; ++j) {
    persistence::AxisState a;
    a.name = cfg_.axes[j].name;
    for (auto& [key, values] : learners_[j].export_state()) a.put(key, std::move(values));
    std::vector<double> filter(snapshot_[j].size());
    estimators_[j].parameter_filter().write_state(filter.data());
    a.put("filter", filter);
    a.put("state_filter", {estimators_[j].state_filter().qx(), estimators_[j].state_filter().rx()});
    st.axes.push_back(std::move(a));
  }
  return st;
}

void Controller::learner_main(std::int64_t first_trial) {
  std::int64_t trial = first_trial;
  // The last good end-of-trial filter state per axis (what a restart resumes from).
  std::vector<std::vector<double>> filter_good;
  std::vector<std::array<double, 2>> sf_good;
  for (const auto& a : persisted_.axes) {
    filter_good.push_back(a.get("filter"));
    const auto& sf = a.get("state_filter");
    sf_good.push_back({sf[0], sf[1]});
  }
  while (true) {
    if (!handed_.try_acquire_for(std::chrono::milliseconds(100))) {
      if (loop_done_.load(std::memory_order_acquire)) break;
      continue;
    }
    TrialSlot& s = slots_[static_cast<std::size_t>(trial & 1)];
    if (s.owner.load(std::memory_order_acquire) != 0 || s.trial != trial) {
      if (loop_done_.load(std::memory_order_acquire)) break;
      continue;
    }
    if (s.reset) {
      reset_learning_on_learner(s, trial, filter_good, sf_good);
      continue;
    }
    TrialSlot& next = slots_[static_cast<std::size_t>((trial + 1) & 1)];
    TrialReport rep;
    rep.trial = trial;
    rep.learned = s.learnable;
    rep.overruns = s.overruns;
    rep.end_realtime_ns = s.end_realtime_ns;
    bool diverged = false;
    for (std::size_t j = 0; j < n_axes_; ++j) {
      AxisSlot& a = s.axes[j];
      const Eigen::VectorXd r = reference_[j].tail(N_);
      const Eigen::VectorXd& yy = cfg_.learning.error_source == ErrorSource::filtered ? a.yf : a.y;
      Eigen::VectorXd e = r - yy.tail(N_);
      Eigen::VectorXd e_meas = r - a.y.tail(N_);
      double sum = 0.0;
      double sum_sq = 0.0;
      double max_abs = 0.0;
      int n_valid = 0;
      for (int k = 0; k < N_; ++k) {
        if (a.valid[static_cast<std::size_t>(k) + 1] != 0) {
          const double m = std::abs(e_meas(k));
          sum += m;
          sum_sq += m * m;
          max_abs = std::max(max_abs, m);
          ++n_valid;
        }
      }
      // Learn only from valid samples, without a notch where one is missing (missing_samples.hpp).
      bridge_invalid_samples(e, a.valid.data() + 1);
      constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
      rep.mae.push_back(n_valid > 0 ? sum / n_valid : kNaN);
      AxisReport ar;
      ar.rms = n_valid > 0 ? std::sqrt(sum_sq / n_valid) : kNaN;
      ar.max_error = n_valid > 0 ? max_abs : kNaN;
      ar.bad_samples = a.bad;
      ar.saturations = a.saturated;
      rep.bad_samples += a.bad;
      rep.saturations += a.saturated;
      if (s.learnable) {
        learners_[j].set_input(a.applied);
        std::optional<TrialEstimate> est;
        if (a.updates >= cfg_.learning.min_update_fraction * N_) {
          const int np = cfg_.axes[j].nominal.parameter_count();
          TrialEstimate t;
          t.model = ArxModel::from_theta(cfg_.axes[j].nominal.na, cfg_.axes[j].nominal.nb,
                                         a.filter_end.data());
          t.covariance = Eigen::Map<const Eigen::MatrixXd>(a.filter_end.data() + np, np, np);
          est = t;
        }
        const LearnOutcome out = learners_[j].learn(e, est);
        rep.solve_ms += out.solve_seconds * 1e3;
        ar.solve_ms = out.solve_seconds * 1e3;
        ar.contraction = out.contraction;
        const int np = cfg_.axes[j].nominal.parameter_count();
        for (int p = 0; p < np; ++p) {
          ar.theta.push_back(a.filter_end[static_cast<std::size_t>(p)]);
          // P is stored column-major after theta: its diagonal is at np + p (np + 1).
          const auto n = static_cast<std::size_t>(np);
          const double var = a.filter_end[n + static_cast<std::size_t>(p) * (n + 1)];
          ar.theta_std.push_back(std::sqrt(std::max(var, 0.0)));
        }
        rep.predictor.push_back(out.predictor);
        if (out.diverged) diverged = true;
        filter_good[j] = a.filter_end;
        sf_good[j] = {a.qx, a.rx};
        next.axes[j].input = learners_[j].input();
        learners_[j].prior().to_theta(next.axes[j].prior.data());
      } else {
        rep.predictor.emplace_back("not learned");
        next.axes[j].input = a.input;
        next.axes[j].prior = a.prior;
      }
      rep.axes.push_back(std::move(ar));
    }
    {
      std::lock_guard<std::mutex> lock(slow_mutex_);
      traces_.clear();
      for (std::size_t j = 0; j < n_axes_; ++j) {
        const AxisSlot& a = s.axes[j];
        traces_.push_back({trial, reference_[j], a.y, a.yf, a.applied});
      }
    }
    if (diverged) {
      learner_fault_.store(true, std::memory_order_release);
      std::lock_guard<std::mutex> lock(slow_mutex_);
      reports_.push_back(rep);
      break;  // nothing more is planned or persisted from a diverging run
    }
    next.trial = trial + 1;
    next.owner.store(1, std::memory_order_release);  // the loop may start trial + 1 now
    next_trial_.store(trial + 1, std::memory_order_release);
    // Persist what a restart needs to run trial + 1 exactly as this run will.
    persistence::LearningState st;
    st.config_hash = hash_;
    st.next_trial = trial + 1;
    for (std::size_t j = 0; j < n_axes_; ++j) {
      persistence::AxisState a;
      a.name = cfg_.axes[j].name;
      for (auto& [key, values] : learners_[j].export_state()) a.put(key, std::move(values));
      if (!s.learnable)
        a.put("input",
              std::vector<double>(next.axes[j].input.data(), next.axes[j].input.data() + N_));
      a.put("filter", filter_good[j]);
      a.put("state_filter", {sf_good[j][0], sf_good[j][1]});
      st.axes.push_back(std::move(a));
    }
    std::string error;
    try {
      persistence::save_state(cfg_.state_dir, st);
    } catch (const std::exception& ex) {
      error = ex.what();
    }
    std::lock_guard<std::mutex> lock(slow_mutex_);
    persisted_ = std::move(st);
    if (!error.empty()) persist_errors_.push_back(error);
    reports_.push_back(rep);
    ++trial;
  }
}

void Controller::reset_learning_on_learner(TrialSlot& handed, std::int64_t& trial,
                                           std::vector<std::vector<double>>& filter_good,
                                           std::vector<std::array<double, 2>>& sf_good) {
  // The loop waits at home (Phase::resetting) and touches neither the estimators nor the slots
  // until reset_done_: both are the learner's until then.
  const LearnerConfig lc = learner_config(cfg_);
  for (std::size_t j = 0; j < n_axes_; ++j) {
    const AxisConfig& a = cfg_.axes[j];
    learners_[j] = AxisLearner(a.nominal, a.x0, reference_[j].tail(N_), lc);
    estimators_[j] =
        AxisEstimator(a.nominal, a.x0, cfg_.learning.filter, cfg_.learning.state_filter);
  }
  persistence::LearningState st = learned_state_for(0);
  for (std::size_t j = 0; j < n_axes_; ++j) {
    filter_good[j] = st.axes[j].get("filter");
    const auto& sf = st.axes[j].get("state_filter");
    sf_good[j] = {sf[0], sf[1]};
  }
  // The old state is kept aside (as --reset-learning does), then the fresh one written.
  std::string error;
  try {
    const std::string path = persistence::state_path(cfg_.state_dir);
    std::error_code ec;
    if (std::filesystem::exists(path, ec)) {
      std::filesystem::rename(
          path, path + ".reset-" + std::to_string(runtime::realtime_ns() / 1000000000), ec);
      if (ec) error = "cannot move " + path + " aside: " + ec.message();
    }
    if (error.empty()) persistence::save_state(cfg_.state_dir, st);
  } catch (const std::exception& ex) {
    error = ex.what();
  }
  handed.reset = false;
  TrialSlot& first = slots_[0];
  for (std::size_t j = 0; j < n_axes_; ++j) {
    first.axes[j].input = learners_[j].input();
    learners_[j].prior().to_theta(first.axes[j].prior.data());
  }
  first.trial = 0;
  trial = 0;
  {
    std::lock_guard<std::mutex> lock(slow_mutex_);
    persisted_ = std::move(st);
    traces_.clear();
    if (!error.empty()) persist_errors_.push_back(error);
  }
  next_trial_.store(0, std::memory_order_release);
  first.owner.store(1, std::memory_order_release);
  reset_done_.store(true, std::memory_order_release);
}

bool Controller::pop_report(TrialReport& r) {
  std::lock_guard<std::mutex> lock(slow_mutex_);
  if (reports_.empty()) return false;
  r = reports_.front();
  reports_.erase(reports_.begin());
  return true;
}

bool Controller::pop_persist_error(std::string& e) {
  std::lock_guard<std::mutex> lock(slow_mutex_);
  if (persist_errors_.empty()) return false;
  e = persist_errors_.front();
  persist_errors_.erase(persist_errors_.begin());
  return true;
}

std::vector<Controller::Trace> Controller::last_traces() const {
  std::lock_guard<std::mutex> lock(slow_mutex_);
  return traces_;
}

persistence::LearningState Controller::learned_state() const {
  std::lock_guard<std::mutex> lock(slow_mutex_);
  return persisted_;
}

}  // namespace akfilc::daemon
