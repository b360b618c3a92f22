#pragma once
// The daemon's controller: a thin facade over its two threads and the hand-off between them.
//
//   loop thread (SCHED_FIFO, mlockall)        learning thread (ordinary)
//   src/daemon/trial_loop.hpp                 src/daemon/trial_learner.hpp
//     each tick: feedback, heartbeats,          waits for a completed trial; the
//     y(k) checks, the filters (5a, 5b),        trial-learning step per axis (5c, 6, 7);
//     following error, clamp, RPDO1, SYNC       persists the state; reports the trial
//                  \                         /
//                   src/daemon/trial_handoff.hpp: two trial slots, four verbs
//
// Neither side waits for the other inside a tick. The facade's commands only set atomics that
// the loop reads at home between trials (src/daemon/shared_state.hpp).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <akfilc/can/bus.hpp>
#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/lifecycle.hpp>
#include <akfilc/daemon/reports.hpp>
#include <akfilc/persistence/state_file.hpp>
#include <akfilc/runtime/loop_stats.hpp>

namespace akfilc::daemon {

class Controller {
 public:
  using Trace = TrialTrace;

  /// `restored`: the persisted state to resume from (its next_trial and inputs), or nullptr.
  Controller(const DaemonConfig& config, can::Bus& bus, const persistence::LearningState* restored,
             LoopHooks hooks = {});
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  void start();
  /// Finish the sample, quick-stop and disable the drives; the learner finishes persisting.
  void request_stop() noexcept;

  // Operators' commands (from any thread but the loop's).
  /// Run n more trials from the next one; only at home (Idle, Finished, Paused).
  CommandResult request_start(std::int64_t n);
  /// Hold at home after the trial in progress (or at once, between trials).
  CommandResult request_pause();
  CommandResult request_resume();
  /// Forget what was learned: back to the nominal models and u_0 = 0 at trial 0, the old state
  /// file kept aside; only at home. Afterwards the daemon waits (Idle) for a start command.
  CommandResult request_reset_learning();
  /// In Fault: clear it and bring the drives up again, then go on with the plan from the trial
  /// that was interrupted (it runs again from its start; a pause given before holds at home).
  /// Refused while the cause is still there (the bus bus-off or error-passive) and after a
  /// divergence (the learner has stopped: restart the daemon).
  CommandResult request_reset_fault();
  /// The trial before which the run ends (-1: until stopped).
  std::int64_t trials_planned() const noexcept;
  bool pause_requested() const noexcept;
  /// Joins both threads (after Finished, Fault or a stop).
  void join();

  Lifecycle state() const noexcept;
  bool done() const noexcept;  ///< Finished, Fault or Stopped, and the loop has ended
  FaultReason fault_reason() const noexcept;
  std::int64_t next_trial() const noexcept;
  const runtime::LoopStats& stats() const noexcept;
  std::uint64_t cycles() const noexcept;

  bool pop_event(Event& e) noexcept;
  bool pop_report(TrialReport& r);
  /// A state write that failed (the run goes on; the message names the path).
  bool pop_persist_error(std::string& e);
  /// Where what was learned stands against the state file (failures, the trial on disk, hold).
  PersistStatus persist_status() const;
  /// Traces of the last completed trial (for CSV), per axis.
  std::vector<Trace> last_traces() const;
  /// The learned state as persisted last (or to persist now).
  persistence::LearningState learned_state() const;
  std::uint64_t config_hash() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace akfilc::daemon
