#pragma once
// What the loop thread, the learner thread and the Controller facade share: lock-free atomics
// and the event ring, nothing that blocks. Operators' commands are requests the loop applies at
// home between trials, so none can disturb a trial in progress.

#include <atomic>
#include <cstdint>

#include <akfilc/daemon/lifecycle.hpp>
#include <akfilc/runtime/loop_stats.hpp>
#include <akfilc/runtime/spsc_ring.hpp>

namespace akfilc::daemon {

/// Requests from the slow side to the loop.
struct Commands {
  std::atomic<bool> stop{false};
  std::atomic<std::int64_t> trial_limit{-1};  ///< the trial before which the run ends; -1: none
  std::atomic<std::int64_t> start{0};         ///< n more trials, applied by the loop at home
  std::atomic<bool> pause{false};
  std::atomic<bool> hold{false};  ///< wait for a start command (after a reset of learning)
  std::atomic<bool> reset_learning{false};
  std::atomic<bool> reset_fault{false};
};

struct SharedState {
  Commands commands;
  std::atomic<Lifecycle> state{Lifecycle::init};  ///< written by the loop only
  std::atomic<FaultReason> fault_reason{FaultReason::none};
  std::atomic<bool> loop_done{false};
  std::atomic<bool> learner_fault{false};  ///< the learner diverged (learner -> loop)
  std::atomic<bool> reset_done{false};     ///< learning reset (learner -> loop)
  /// trial.on_persist_failure: pause and the learned state is not on disk (learner -> loop):
  /// the loop holds at home until the learner's retry writes it.
  std::atomic<bool> persist_hold{false};
  std::atomic<std::int64_t> next_trial{0};  ///< the first trial not yet learned from
  runtime::LoopStats stats;
  runtime::SpscRing<Event, 256> events;  ///< the loop's events, popped by the main thread

  bool stopping() const noexcept {
    return loop_done.load(std::memory_order_acquire) ||
           commands.stop.load(std::memory_order_acquire);
  }
};

}  // namespace akfilc::daemon
