#include "trial_handoff.hpp"

namespace akfilc::daemon {

TrialHandoff::TrialHandoff(std::size_t axes, int samples) {
  for (auto& o : slots_) {
    o.slot.axes.resize(axes);
    for (AxisSlot& a : o.slot.axes) {
      a.input = Eigen::VectorXd::Zero(samples);
      a.applied = Eigen::VectorXd::Zero(samples);
      a.y = Eigen::VectorXd::Zero(samples + 1);
      a.yf = Eigen::VectorXd::Zero(samples + 1);
      a.valid.assign(static_cast<std::size_t>(samples) + 1, 0);
    }
  }
}

TrialSlot* TrialHandoff::loop_take(std::int64_t trial) noexcept {
  Owned& o = owned(trial);
  if (o.owner.load(std::memory_order_acquire) != loop || o.slot.trial != trial) return nullptr;
  return &o.slot;
}

void TrialHandoff::loop_give(TrialSlot& slot) noexcept {
  owned(slot).owner.store(learner, std::memory_order_release);
  handed_.release();
}

TrialSlot* TrialHandoff::learner_take(std::int64_t trial, std::chrono::milliseconds wait) {
  if (!handed_.try_acquire_for(wait)) return nullptr;
  Owned& o = owned(trial);
  if (o.owner.load(std::memory_order_acquire) != learner || o.slot.trial != trial) return nullptr;
  return &o.slot;
}

void TrialHandoff::learner_give(TrialSlot& slot, std::int64_t trial) noexcept {
  slot.trial = trial;
  owned(slot).owner.store(loop, std::memory_order_release);
}

}  // namespace akfilc::daemon
