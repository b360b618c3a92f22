#pragma once
// The learning thread (an ordinary thread): waits for a completed trial, runs the trial-learning
// step per axis (learning/trial_learning.hpp: the predictor, the ILC update, the diagnostics),
// writes u_{i+1} and the prior into the other slot and gives it to the loop, persists the
// learned state and reports the trial. It also resets learning when the loop hands it a reset.

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "shared_state.hpp"
#include "trial_handoff.hpp"
#include <akfilc/daemon/config.hpp>
#include <akfilc/daemon/reports.hpp>
#include <akfilc/estimation/filter_snapshot.hpp>
#include <akfilc/learning/axis_learner.hpp>
#include <akfilc/learning/trial_learning.hpp>
#include <akfilc/persistence/state_file.hpp>

namespace akfilc::daemon {

class TrialLearner {
 public:
  TrialLearner(const DaemonConfig& config, const std::vector<Eigen::VectorXd>& reference,
               TrialHandoff& handoff, SharedState& shared, std::uint64_t config_hash);

  /// Before the threads start: resume from a persisted state. Throws std::invalid_argument
  /// (or persistence::StateError) naming what does not fit this configuration.
  void restore(const persistence::LearningState& state);
  /// The filters' state to start (or resume) from, per axis.
  const std::vector<FilterSnapshot>& filters() const noexcept { return good_; }
  /// Before the threads start: writes `trial`'s input into its slot and gives it to the loop.
  void plan_first_trial(std::int64_t trial) noexcept;
  /// The thread's body, from the first trial to learn until the loop has ended.
  void run(std::int64_t first_trial);

  // The slow side (main thread), under a mutex.
  bool pop_report(TrialReport& r);
  bool pop_persist_error(std::string& e);
  PersistStatus persist_status() const;
  std::vector<TrialTrace> last_traces() const;
  persistence::LearningState learned_state() const;

 private:
  /// false: learning diverged (nothing more is planned or persisted).
  bool learn(TrialSlot& done, std::int64_t trial);
  void learn_axis(std::size_t j, const TrialSlot& done, AxisSlot& next, TrialReport& rep,
                  bool& diverged);
  void reset(TrialSlot& handed, std::int64_t& trial);
  void plan(TrialSlot& slot) noexcept;
  std::vector<FilterSnapshot> fresh_filters() const;
  /// What a restart needs to run `next_trial` as this run will; `kept`: a trial not learned
  /// from, whose input is kept.
  persistence::LearningState state_for(std::int64_t next_trial, const TrialSlot* kept) const;
  /// Writes the state file (the old one moved aside first if asked); the error, or "".
  std::string persist(const persistence::LearningState& state, bool old_aside) const;
  void publish(const TrialSlot& done, std::int64_t trial);
  /// Records a write of the state resuming at `next_trial` (error "" when it succeeded), under
  /// mutex_; `counted`: a trial's or a reset's write, not a retry of the same state.
  void note_write(const std::string& error, std::int64_t next_trial, bool counted);
  /// Writes the latest learned state again if it is not on disk and a retry is due.
  void retry_write(bool now);

  const DaemonConfig& cfg_;
  const std::vector<Eigen::VectorXd>& reference_;
  TrialHandoff& handoff_;
  SharedState& shared_;
  std::uint64_t hash_;
  int N_;
  std::vector<LearnerConfig> learner_config_;  ///< per axis (its within-trial correction)
  TrialStepConfig step_config_;
  std::vector<AxisLearner> learners_;
  std::vector<FilterSnapshot> good_;  // the last learned end-of-trial filters (what is persisted)
  bool pending_aside_ = false;  // a reset's write failed: the old file is still to be kept aside
  std::chrono::steady_clock::time_point last_write_{};

  mutable std::mutex mutex_;  // the slow side's outputs below
  std::vector<TrialReport> reports_;
  std::vector<std::string> persist_errors_;
  persistence::LearningState persisted_;  // written by the learner thread only
  PersistStatus status_;                  // written by the learner thread only
  std::vector<TrialTrace> traces_;
};

}  // namespace akfilc::daemon
