// The loop thread's trial: the home command, SYNC #0, the samples, the end (trial_loop.hpp).

#include <cmath>
#include <limits>

#include "trial_loop.hpp"
#include <akfilc/runtime/realtime.hpp>

namespace akfilc::daemon {

void TrialLoop::begin_trial() noexcept {
  if (hooks_.trial_started != nullptr) hooks_.trial_started();
  for (std::size_t j = 0; j < n_axes_; ++j) {
    estimators_[j].save(trial_start_[j]);
    slot_->axes[j].bad = 0;
    slot_->axes[j].saturated = 0;
    corrections_[j].begin_trial(slot_->axes[j].plan, slot_->axes[j].input.cwiseAbs().maxCoeff());
    // The jump check starts from the homed position: a lost y(0) must not leave the previous
    // trial's last sample (and index) as the reference.
    y_prev_[j] = cfg_.axes[j].x0;
    k_valid_[j] = 0;
  }
  enter(Phase::homing);
  const std::int64_t now_ns = runtime::monotonic_ns();
  master_.begin_homing(static_cast<double>(now_ns) * 1e-9);
  homed_ = false;
  overruns_at_start_ = shared_.stats.overruns.load(std::memory_order_relaxed);
  k_ = 0;
  homing_tick(now_ns);  // axes homed by the edge alone get it in this tick
}

void TrialLoop::homing_tick(std::int64_t now_ns) noexcept {
  if (!homed_) {
    // Homing by method takes SDO transfers and the drives' own time (homing.hpp); a failure
    // faults the master, which the next tick's check_faults() takes.
    if (master_.homing_step(static_cast<double>(now_ns) * 1e-9) != drive::CanMaster::Homing::done)
      return;
    homed_ = true;
    home_sent_ns_ = runtime::monotonic_ns();  // after the sends
    return;
  }
  // SYNC #0 waits at least half a period after the home command, not just for the next tick
  // (which can follow a late one at once): a drive that took SYNC #0 before its home command
  // would answer it from where the last trial ended and run the trial one sample behind.
  const auto half_period_ns = static_cast<std::int64_t>(std::llround(cfg_.trial.period * 0.5e9));
  if (now_ns - home_sent_ns_ < half_period_ns) return;
  master_.take_feedback();  // a late reply to the last trial's final SYNC is not y(0)
  master_.send_sync();      // SYNC #0: the drives report y(0)
  enter(Phase::running);
}

void TrialLoop::running_tick() noexcept {
  for (std::size_t j = 0; j < n_axes_; ++j) {
    if (!take_sample(j, slot_->axes[j])) return;  // faulted
  }
  master_.take_feedback();
  if (k_ < N_) {
    send_inputs(*slot_);
    ++k_;
  } else {
    end_trial();
  }
}

bool TrialLoop::take_sample(std::size_t j, AxisSlot& a) noexcept {
  const AxisConfig& ax = cfg_.axes[j];
  const drive::AxisFeedback& fb = master_.feedback(j);
  bool valid = fb.fresh;
  double y = fb.position;
  if (!fb.fresh) {
    shared_.stats.missing_feedback.fetch_add(1, std::memory_order_relaxed);
  } else if (fb.counts == std::numeric_limits<std::int32_t>::max() ||
             fb.counts == std::numeric_limits<std::int32_t>::min() ||
             (k_ > 0 && std::abs(y - y_prev_[j]) > ax.max_step * (k_ - k_valid_[j]))) {
    // Impossible: an encoder extreme, or a jump beyond what the axis can move in the samples
    // since the last good one (so that a gap of lost samples does not reject all that follow).
    valid = false;
    shared_.stats.rejected_samples.fetch_add(1, std::memory_order_relaxed);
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
    estimators_[j].begin_trial(a.prior, y, valid);
    a.yf(0) = y;
  } else {
    a.yf(k) = estimators_[j].step(a.applied(k - 1), y, valid);
  }
  const double following = reference_[j](k) - y;
  if (valid && std::abs(following) > ax.following_error_max) {
    enter_fault(FaultReason::following_error, static_cast<int>(j), 0, following);
    return false;
  }
  return true;
}

void TrialLoop::send_inputs(TrialSlot& s) noexcept {
  for (std::size_t j = 0; j < n_axes_; ++j) {
    AxisSlot& a = s.axes[j];
    const double limit = cfg_.axes[j].u_max;
    const auto k = static_cast<Eigen::Index>(k_);
    double u = corrections_[j].input(
        k_, a.input(k), reference_[j](k + 1), reference_[j](k) - a.y(k),
        a.valid[static_cast<std::size_t>(k_)] != 0, estimators_[j].parameter_filter());
    if (!(std::abs(u) <= limit)) {  // also catches NaN
      u = std::isnan(u) ? 0.0 : std::copysign(limit, u);
      ++a.saturated;
      shared_.stats.saturations.fetch_add(1, std::memory_order_relaxed);
    }
    a.applied(k_) = u;
    u_now_[j] = u;
  }
  master_.send_commands(u_now_.data());
  master_.send_sync();
}

void TrialLoop::end_trial() noexcept {
  TrialSlot& s = *slot_;
  s.learnable = true;
  for (std::size_t j = 0; j < n_axes_; ++j) {
    AxisSlot& a = s.axes[j];
    estimators_[j].save(a.filter_end);
    a.correction = corrections_[j].report();
    if (a.bad > cfg_.trial.max_bad_fraction * (N_ + 1)) s.learnable = false;
  }
  if (!s.learnable) {
    for (std::size_t j = 0; j < n_axes_; ++j) estimators_[j].restore(trial_start_[j]);
    emit(Event::of(Event::Type::trial_rejected, trial_));
  }
  s.overruns = shared_.stats.overruns.load(std::memory_order_relaxed) - overruns_at_start_;
  s.end_realtime_ns = runtime::realtime_ns();
  if (hooks_.trial_finished != nullptr) hooks_.trial_finished();
  handoff_.loop_give(s);
  slot_ = nullptr;
  enter(Phase::learning);
  ++trial_;
  wait_at_home_from(runtime::monotonic_ns());
}

void TrialLoop::abandon_trial() noexcept {
  if (!in_trial()) return;
  if (hooks_.trial_finished != nullptr) hooks_.trial_finished();
  for (std::size_t j = 0; j < n_axes_; ++j) estimators_[j].restore(trial_start_[j]);
}

void TrialLoop::enter_fault(FaultReason r, int axis, std::uint16_t code, double value,
                            const drive::SdoFailure& sdo) noexcept {
  if (phase_ == Phase::fault) return;
  // A reset of learning in progress goes on after a fault reset (the learner owns it).
  after_connecting_ = phase_ == Phase::resetting ? Phase::resetting : Phase::idle;
  master_.quick_stop();
  master_.disable();
  abandon_trial();
  shared_.fault_reason.store(r, std::memory_order_release);
  Event e = Event::of(Event::Type::fault, trial_);
  e.reason = r;
  e.axis = axis;
  e.code = code;
  e.value = value;
  e.sdo = sdo;
  emit(e);
  enter(Phase::fault);
}

}  // namespace akfilc::daemon
